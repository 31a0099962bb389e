// mrac verify: replay output files in MuJoCo with contacts (the filtered motion and the unfiltered
// reference), store the simulation in the .h5 and add it to the report (docs/verify.md).
#include <filesystem>
#include <iostream>

#include "clip_file.hpp"
#include "commands.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/report_writer.hpp"
#include "verify_clip.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
struct VerifyOptions {
  std::vector<std::string> files;
  std::string robot;
  double friction = 0;
  VerifySettings sim;
};

int verify_one(const std::string& path, const VerifyOptions& o) {
  ReopenedClip c = reopenClip(path, o.robot, o.friction);
  const double mu = o.friction > 0 ? o.friction : c.params.value("friction", FeasibilityOptions().friction_coefficient);
  const verify::Verification v = verifyClip(c.robot_arg, c.urdf, c.robot, c.file.result, o.sim, mu);
  c.file.verification = v;
  c.report_json["verify"] = json::parse(formats::verificationJson(v));
  rewriteOutputs(c, true);
  std::cout << path << ": " << verificationLine(v) << "\n";
  for (const auto& why : v.filtered.reasons) std::cout << "  - filtered: " << why << "\n";
  if (v.has_reference)
    for (const auto& why : v.reference.reasons) std::cout << "  - reference: " << why << "\n";
  else
    std::cout << "  - no reference trajectory in this file (written before mrac recorded it): reference not replayed\n";
  std::cout << "  simulated CoP vs filtered ZMP: median " << 100 * v.filtered_agreement.median << " cm, 95th percentile "
            << 100 * v.filtered_agreement.p95 << " cm; " << v.filtered.wall_seconds + v.reference.wall_seconds << " s\n";
  return v.filtered.verdict == verify::ReplayVerdict::Stands ? kOk : kInfeasible;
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
  sub->add_option("files", opt->files, "Output files (.h5) written by mrac run or batch")->required()->check(CLI::ExistingFile);
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--friction", opt->friction, "Floor friction coefficient (default: the recorded --friction)");
  addVerifyFlags(sub, opt->sim);
  sub->footer(
      "Simulates the filtered output and the unfiltered reference with the output torques as feed-forward\n"
      "plus joint PD tracking (docs/verify.md), adds verify/ to the .h5 and the verdicts and plots to the\n"
      "report. Exit status 5 when a filtered replay does not stand.\n\n"
      "Examples:\n  mrac verify mrac-out/demo_reach_wave.h5\n  mrac verify out/*.h5 --pd-leg-bandwidth 2");
  sub->callback([opt, &exit_code]() { exit_code = run_verify(*opt); });
}

}  // namespace mrac::tool
