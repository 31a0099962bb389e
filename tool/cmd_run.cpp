// mrac run: one clip through the whole pipeline (read, retarget, IK, MRAC filter) and its outputs.
#include <filesystem>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "folder_lock.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/row_spill_file.hpp"
#include "mrac/formats/sha256.hpp"
#include "mujoco_log.hpp"
#include "run_settings.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;

namespace {
struct RunOptions {
  std::string clip;
  std::string out = "mrac-out";
  RunSettings settings;
};

int run_run(CLI::App* sub, RunOptions& o) {
  try {
    applyParamsFile(sub, o.settings);
  } catch (const std::exception& e) {
    std::cerr << "mrac run: " << e.what() << "\n";
    return kUsage;
  }
  const RunSettings& s = o.settings;
  std::string dir = o.out, name = fs::path(o.clip).stem().string();
  if (fs::path(o.out).extension() == ".h5") {
    dir = fs::path(o.out).parent_path().string();
    name = fs::path(o.out).stem().string();
    if (dir.empty()) dir = ".";
  }
  Robot robot;
  SkeletonMotion motion;
  ClipInputs in;
  try {
    robot = formats::loadRobot(s.robot, s.urdf);
    resolveRobotDefaults(o.settings, robot);
    loadSkeletonMap(o.settings);
    loadBodyModel(o.settings);
    formats::ClipReadOptions ro = clipReadOptions(s);
    // The frames to an unnamed file as they are read (issue 18), in the output's folder or, not made
    // yet, the nearest folder above it that is.
    ro.frame_spill = formats::fileRowSpills(existingFolderOf(dir), "the clip's frames");
    motion = formats::readClip(o.clip, ro);
    in.clip_path = o.clip;
    in.clip_sha256 = formats::sha256File(o.clip);
    in.params_json = settingsJson(s);
    in.params_sha256 = formats::sha256Hex(in.params_json);
  } catch (const formats::OutputError& e) {  // the clip's frames cannot be spilled (a full disk): not the input
    std::cerr << "mrac run: " << e.what() << "\n";
    return kOutput;
  } catch (const std::exception& e) {
    std::cerr << "mrac run: " << e.what() << "\n";
    return kBadInput;
  }
  try {  // options the robot makes invalid (a margin of half its foot) are a usage error, before the IK
    validateFilterOptions(robot, pipelineOptions(s).filter);
    checkClipWorkload(motion, s);  // and settings that make the clip too much work (control steps)
  } catch (const std::invalid_argument& e) {
    std::cerr << "mrac run: " << e.what() << "\n";
    return kUsage;
  }
  try {
    formats::checkWritableFolder(dir);  // a read-only or full folder before the computing, not after
    // Not into a folder a batch is writing to (its lock, held shared until this process ends).
    if (const std::string busy = lockOutputFolder(dir, FolderLock::Shared); !busy.empty())
      throw formats::OutputError(busy);
    std::error_code ec;
    fs::create_directories(dir, ec);
    checkFreeSpace(existingFolderOf(dir), clipDiskNeed(motion, robot, s), "the run of " + o.clip);
    const ClipPaths paths = clipPaths(dir, name, s.exports);
    PipelineOptions po = pipelineOptions(s);
    streamRecord(po, paths.h5, robot, s);  // the record to the .h5's temporary as it is made (issue 18)
    const ClipOutput out = processMotion(robot, motion, po);
    motion.releaseFrames();  // the frames are not needed past the pipeline
    std::optional<verify::Verification> v;
    if (s.verify) {
      keepMujocoLogIn(dir);  // MUJOCO_LOG.TXT beside the outputs, not in the current folder
      v = verifyClip(s.robot, s.urdf, robot, out.result, s.sim, s.friction);
    }
    writeClipOutputs(paths, robot, out, in, s, v ? &*v : nullptr);
    const FeasibilityReport& r = out.report;
    std::cout << o.clip << ": " << verdictName(r.verdict) << "\n";
    for (const auto& why : r.reasons) std::cout << "  - " << why << "\n";
    if (!r.tasks.empty()) std::cout << "  task mode " << r.tasks << ": " << r.tasks_reason << "\n";
    if (r.froude_timing)
      std::cout << "  Froude timing: the robot's legs are " << r.leg_scale << " of the actor's, the clip played at "
                << r.playback_speed << "x\n";
    if (v) std::cout << "  " << verificationLine(*v) << "\n  " << replayScope(*v, r, out.result.rate) << "\n";
    std::cout << "  " << out.result.steps() << " steps at " << s.rate << " Hz; retarget " << out.seconds_retarget
              << " s, IK " << out.seconds_ik << " s, filter " << out.seconds_filter << " s\n";
    std::cout << "  wrote " << paths.h5 << ", " << paths.report << ", " << paths.html << ", " << paths.csv;
    for (const std::string& f : paths.exportFiles()) std::cout << ", " << f;
    std::cout << "\n";
    const bool fell = v && v->filtered.verdict != verify::ReplayVerdict::Stands;
    return r.verdict == Verdict::Infeasible ? kInfeasible : fell ? kReplayFell : kOk;
  } catch (const formats::OutputError& e) {
    std::cerr << "mrac run: " << e.what() << "\n";
    return kOutput;
  } catch (const MocapError& e) {  // a clip retargeting refuses (a skeleton no table or map names): the input
    std::cerr << "mrac run: " << e.what() << "\n";  // names the clip (or the skeleton map) and the fault
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "mrac run: " << o.clip << ": " << e.what() << "\n";
    return kFailure;
  }
}
}  // namespace

void setup_run(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand("run", "One mocap clip through retargeting, IK and the MRAC balance filter");
  sub->add_option("clip", opt->clip,
                  "Mocap clip (.bvh, .amc with its .asf beside it, .c3d, or an AMASS .npz with --body-model)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--out", opt->out, "Output folder, or a path ending in .h5 naming the outputs")
      ->capture_default_str();
  addRunFlags(sub, opt->settings);
  sub->footer(
      "Outputs: <name>.h5 (everything, docs/formats.md), <name>.report.json (feasibility), <name>.html (report\n"
      "with plots), <name>.robot.csv (joint positions and velocities, URDF order; '#' lines give the units, the\n"
      "status and usable_until_s), with --json-trajectory yes <name>.trajectory.json, and with --export "
      "npz|mujoco|ros2\n"
      "the exports of mrac export beside them (--output-fps, --clip-only). Every trajectory starts\n"
      "and ends at rest in the standing posture. Exit status: 0 feasible, 5 infeasible, 6 the --verify replay\n"
      "did not stand (docs/cli.md).\n\n"
      "Examples:\n"
      "  mrac run data/demo_reach_wave.bvh\n"
      "  mrac run clip.bvh --robot talos --speed 1.5 -o out/\n"
      "  mrac run clip.bvh --verify            (also replay it in MuJoCo: docs/verify.md)\n"
      "  mrac run 07_05.amc --asf 07.asf --rate 500 --params params.json\n"
      "  mrac run walk_poses.npz --body-model smplh/male/model.npz   (AMASS: docs/mocap.md)");
  sub->callback([opt, sub, &exit_code]() { exit_code = run_run(sub, *opt); });
}

}  // namespace mrac::tool
