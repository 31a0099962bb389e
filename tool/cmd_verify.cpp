// mrac verify: replay output files in MuJoCo with contacts, store the simulation in the .h5 and add it
// to the report (docs/verify.md). Mode pd (default): the filtered motion and the unfiltered reference
// on a position-controlled robot (joint PD + feed-forward). Mode closed-loop: the MRAC filter drives
// a torque-controlled robot on the recorded reference, the measured state fed back every step.
#include <filesystem>
#include <iostream>

#include "clip_file.hpp"
#include "commands.hpp"
#include "flag_bounds.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mujoco_log.hpp"
#include "verify_clip.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;

namespace {
struct VerifyOptions {
  std::vector<std::string> files;
  std::string robot;
  double friction = 0;
  std::string mode = "pd";  // pd | closed-loop
  double control_rate = verify::ClosedLoopOptions().control_rate;  // Hz, closed loop
  VerifySettings sim;
};

// The closed loop: verify/closed_loop in the .h5 and "closed_loop" in the report; the PD replays of
// an earlier `mrac verify`, and everything else, kept as they are.
int closed_loop_one(ReopenedClip& c, const std::string& path, const VerifyOptions& o, double mu) {
  const FilterOptions filter = recordedFilterOptions(c.attr("parameters"));
  verify::ClosedLoopResult cl =
      closedLoopClip(c.robot_arg, c.urdf, c.robot, c.file.result, filter, o.sim, o.control_rate, mu);
  c.report.closed_loop_json = formats::closedLoopJson(cl);
  c.file.closed_loop = std::move(cl);
  rewriteOutputs(c, true);
  const verify::ClosedLoopResult& r = *c.file.closed_loop;
  std::cout << path << ": " << closedLoopLine(r) << "\n";
  for (const auto& why : r.replay.reasons) std::cout << "  - " << why << "\n";
  if (!r.note.empty()) std::cout << "  - " << r.note << "\n";
  std::cout << "  " << r.replay.wall_seconds << " s\n";
  return r.replay.verdict == verify::ReplayVerdict::Stands ? kOk : kReplayFell;
}

int verify_one(const std::string& path, const VerifyOptions& o) {
  keepMujocoLogIn(std::filesystem::path(path).parent_path().string());  // beside the output, not in the current folder
  ReopenedClip c = reopenClip(path, o.robot, o.friction);
  const double mu = o.friction > 0 ? o.friction : c.params.value("friction", FeasibilityOptions().friction_coefficient);
  if (o.mode == "closed-loop") return closed_loop_one(c, path, o, mu);
  const verify::Verification v = verifyClip(c.robot_arg, c.urdf, c.robot, c.file.result, o.sim, mu);
  c.file.verification = v;
  const std::string scope = replayScope(v, c.report.feasibility, c.file.result.rate);
  c.report.verify_json = formats::verificationJson(v, scope);
  rewriteOutputs(c, true);
  std::cout << path << ": " << verificationLine(v) << "\n  " << scope << "\n";
  for (const auto& why : v.filtered.reasons) std::cout << "  - filtered: " << why << "\n";
  if (v.has_reference)
    for (const auto& why : v.reference.reasons) std::cout << "  - reference: " << why << "\n";
  else
    std::cout << "  - no reference trajectory in this file (written before mrac recorded it): reference not replayed\n";
  std::cout << "  simulated CoP vs filtered ZMP: median " << 100 * v.filtered_agreement.median
            << " cm, 95th percentile " << 100 * v.filtered_agreement.p95 << " cm; "
            << v.filtered.wall_seconds + v.reference.wall_seconds << " s\n";
  return v.filtered.verdict == verify::ReplayVerdict::Stands ? kOk : kReplayFell;
}

int run_verify(const VerifyOptions& o) {
  if (!verifyAvailable()) {
    std::cerr << "mrac verify: this mrac was built without MuJoCo (-DMRAC_WITH_MUJOCO=OFF)\n";
    return kFailure;
  }
  int rc = kOk;
  for (const auto& f : o.files) {
    int r = kOk;
    try {
      r = verify_one(f, o);
    } catch (const formats::OutputError& e) {
      std::cerr << "mrac verify: " << e.what() << "\n";
      r = kOutput;
    } catch (const BoundRefused& e) {  // the simulation steps past their ceiling: a usage error, as a refused flag
      std::cerr << "mrac verify: " << f << ": " << e.what() << "\n";
      r = kUsage;
    } catch (const std::exception& e) {
      std::cerr << "mrac verify: " << f << ": " << e.what() << "\n";
      r = kBadInput;
    }
    if (r != kOk && rc == kOk) rc = r;
  }
  return rc;
}
}  // namespace

void setup_verify(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand("verify", "Replay output files in MuJoCo with contacts: does the robot stay up?");
  sub->add_option("files", opt->files, "Output files (.h5) written by mrac run or batch")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--friction", opt->friction, "Floor friction coefficient (default: the recorded --friction)")
      ->check(bounded(0.01, 5, "", "a foot without friction cannot carry any horizontal force",
                      "no sole on a floor grips five times its load", false, "the recorded one"));
  sub->add_option("--mode", opt->mode,
                  "pd: the output and the reference on a position-controlled robot (joint PD); closed-loop: the MRAC "
                  "filter drives a torque-controlled robot, the measured state fed back")
      ->capture_default_str()
      ->check(CLI::IsMember({"pd", "closed-loop"}));
  sub->add_option("--control-rate", opt->control_rate,
                  "Closed loop: the filter's rate [Hz] (the reference is interpolated)")
      ->capture_default_str()
      ->check(bounded(50, 10000, "Hz",
                      "a control step longer than 20 ms is too coarse for the filter (as run's --rate)",
                      "the filter runs at most once per simulation step (10 kHz: 0.1 ms)"));
  addVerifyFlags(sub, opt->sim);
  sub->footer(
      "--mode pd (default) simulates the filtered output and the unfiltered reference with the output\n"
      "torques as feed-forward plus joint PD tracking; --mode closed-loop runs the MRAC filter on the\n"
      "recorded reference against the simulated robot's measured state and applies its torques (the\n"
      "paper's experiment, figs. 8-9). Each adds its group under verify/ in the .h5 (the other kept) and\n"
      "its verdict and plots to the report (docs/verify.md). Exit status 6 when the filtered replay\n"
      "(pd) or the closed loop does not stand.\n\n"
      "Examples:\n  mrac verify mrac-out/demo_reach_wave.h5\n  mrac verify out/*.h5 --pd-leg-bandwidth 2\n"
      "  mrac verify mrac-out/demo_reach_wave.h5 --mode closed-loop");
  sub->callback([opt, &exit_code]() { exit_code = run_verify(*opt); });
}

}  // namespace mrac::tool
