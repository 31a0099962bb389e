// mrac export: an output file as the files RL, MuJoCo and ROS 2 users load directly (formats/export.hpp,
// docs/formats.md "Exports").
#include <filesystem>
#include <iostream>

#include "clip_file.hpp"
#include "commands.hpp"
#include "flag_bounds.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/export.hpp"
#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;

namespace {

struct ExportOptions {
  std::string file;  // the .h5
  std::string format;  // npz | mujoco | ros2
  double fps = 0;  // 0: the recorded rate
  std::string out;  // empty: beside the .h5
  std::string robot;  // overrides the recorded robot config
  bool clip_only = false;  // the rows from clip_start to usable_until
  std::string mjcf;  // mujoco: the user's MJCF (its joint order and names) instead of the one mrac writes
};

int run_export(const ExportOptions& o) {
  const std::string out = o.out.empty() ? formats::exportPathBeside(o.file, o.format) : o.out;
  if (!o.mjcf.empty() && o.format != "mujoco") {
    std::cerr << "mrac export: --mjcf goes with --format mujoco\n";
    return kUsage;
  }
  std::error_code ec;
  for (const std::string& p : formats::exportFiles(out, o.format, !o.mjcf.empty()))
    if (fs::equivalent(p, o.file, ec)) {
      std::cerr << "mrac export: " << p << " is the input file: choose another -o\n";
      return kUsage;
    }
  try {
    const ReopenedClip c = reopenClip(o.file, o.robot);
    formats::ExportMotion m;
    try {
      m = formats::exportMotion(c.file.result, c.report.feasibility, o.fps);
      if (o.clip_only) formats::cutToClip(m);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(o.file + ": " + e.what());
    }
    const fs::path dir = fs::path(out).parent_path();
    formats::checkWritableFolder(dir.empty() ? "." : dir.string());
    const std::string also = formats::writeExport(o.format, out, c.robot, c.robot_arg, c.urdf, m, o.mjcf);
    std::cout << o.file << ": " << o.format << " export, " << m.frames() << " frames at " << m.fps << " Hz (clip from "
              << m.clip_start << " s, usable until " << m.usable_until << " s): " << out << also << "\n";
    return kOk;
  } catch (const formats::OutputError& e) {
    std::cerr << "mrac export: " << e.what() << "\n";
    return kOutput;
  } catch (const std::exception& e) {
    std::cerr << "mrac export: " << e.what() << "\n";
    return kBadInput;
  }
}

}  // namespace

void setup_export(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export", "Export an output file for RL (GMR-style npz), MuJoCo (qpos/qvel + MJCF) or ROS 2 (JointTrajectory)");
  sub->add_option("file", opt->file, "Output file (.h5) written by mrac run or batch")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--format", opt->format,
                  "npz: GMR-style motion (root_pos, root_rot x y z w, dof_pos, local_body_pos, ...); mujoco: qpos, "
                  "qvel in MuJoCo's conventions and joint order, with the MJCF written beside (.xml); ros2: "
                  "trajectory_msgs/JointTrajectory YAML, the base as a nav_msgs/Path YAML beside (.base_path.yaml)")
      ->required()
      ->check(CLI::IsMember({"npz", "mujoco", "ros2"}));
  sub->add_option("--fps", opt->fps, "Rate of the export (Hz), resampled from the output (default: its own rate)")
      ->check(bounded(1, formats::kMaxExportFps, "Hz", "fewer than one frame a second cannot follow a motion",
                      "above the closed loop's 1 kHz control rate the rows only interpolate"));
  sub->add_option("-o,--output", opt->out,
                  "Export file (default beside the .h5: NAME.npz, NAME.mujoco.npz, NAME.ros2.yaml)");
  sub->add_flag("--clip-only", opt->clip_only,
                "Only the rows from clip_start to usable_until: without the lead-in from standing and the return to "
                "standing (the first row is then not at rest)");
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--mjcf", opt->mjcf,
                  "mujoco: qpos/qvel in the joint order of this MJCF (e.g. MuJoCo Menagerie's; joints matched by "
                  "name, '_joint' added or removed) instead of the MJCF mrac writes")
      ->check(CLI::ExistingFile);
  sub->footer(
      "The rows keep the lead-in from standing and the return to standing unless --clip-only: clip_start and\n"
      "usable_until are recorded in every export (docs/formats.md \"Exports\").\n"
      "Examples:\n  mrac export out/demo_reach_wave.h5 --format npz --fps 30\n"
      "  mrac export out/demo_reach_wave.h5 --format mujoco -o demo.npz   (and demo.xml)\n"
      "  mrac export out/h1/demo_reach_wave.h5 --format mujoco --mjcf mujoco_menagerie/unitree_h1/h1.xml\n"
      "  mrac export out/demo_reach_wave.h5 --format ros2 --fps 50");
  sub->callback([opt, &exit_code]() { exit_code = run_export(*opt); });
}

}  // namespace mrac::tool
