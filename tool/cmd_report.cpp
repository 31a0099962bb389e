// mrac report: regenerate the feasibility report (JSON and HTML) of an output file.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
struct ReportOptions {
  std::vector<std::string> files;
  std::string robot;  // overrides the recorded robot config
  double friction = 0;
};

int report_one(const std::string& path, const ReportOptions& o) {
  const formats::ClipFile f = formats::readClipOutput(path);
  auto attr = [&](const char* k) {
    auto it = f.attributes.find(k);
    return it == f.attributes.end() ? std::string() : it->second;
  };
  const json params = attr("parameters").empty() ? json::object() : json::parse(attr("parameters"));
  const std::string robot_path = o.robot.empty() ? attr("robot_config") : o.robot;
  const Robot robot = formats::loadRobot(robot_path, o.robot.empty() ? attr("urdf") : "");
  if (robot.model.nq != f.result.q.cols)
    throw std::runtime_error(path + ": recorded for a robot with nq = " + std::to_string(f.result.q.cols) + ", " +
                             robot_path + " has nq = " + std::to_string(robot.model.nq));
  FeasibilityOptions fo;
  fo.friction_coefficient = o.friction > 0 ? o.friction : params.value("friction", fo.friction_coefficient);
  FeasibilityReport rep = assessFeasibility(robot, f.result, params.value("margin", 0.015), fo);
  json old = attr("report").empty() ? json::object() : json::parse(attr("report"));
  if (old.contains("ik")) {  // the IK figures are not in the per-step tables: carried over
    const json& ik = old["ik"];
    rep.ik_available = true;
    for (int k = 0; k < 2; ++k) {
      rep.ik_hand_error_median[k] = ik["hand_error_median_m"][k].is_number() ? ik["hand_error_median_m"][k].get<double>() : NAN;
      rep.ik_hand_error_p95[k] = ik["hand_error_p95_m"][k].is_number() ? ik["hand_error_p95_m"][k].get<double>() : NAN;
    }
    rep.ik_min_capsule_distance = ik.value("min_self_collision_distance_m", 0.0);
    rep.collision_margin = ik.value("collision_margin_m", 0.0);
    rep.ik_not_converged = ik.value("not_converged_steps", 0);
    rep.ik_torso_limited = ik.value("torso_limited_steps", 0);
    rep.ik_legs_unreachable = ik.value("legs_unreachable_steps", 0);
  }
  json j = json::parse(formats::reportJson(rep, attr("clip"), robot.model.name));
  if (old.contains("input")) j["input"] = old["input"];
  const fs::path base = fs::path(path).replace_extension("");
  formats::writeFileAtomic(base.string() + ".report.json", j.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
  formats::writeFileAtomic(base.string() + ".html", formats::htmlReport(robot, f.result, rep, fs::path(attr("clip")).filename().string()));
  std::cout << path << ": " << verdictName(rep.verdict) << " (report rewritten: " << base.string() << ".report.json, .html)\n";
  return rep.verdict == Verdict::Infeasible ? kInfeasible : kOk;
}

int run_report(const ReportOptions& o) {
  int rc = kOk;
  for (const auto& f : o.files) {
    try {
      const int r = report_one(f, o);
      if (r != kOk && rc == kOk) rc = r;
    } catch (const formats::OutputError& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      rc = kOutput;
    } catch (const std::exception& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      rc = kBadInput;
    }
  }
  return rc;
}
}  // namespace

void setup_report(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* sub = app.add_subcommand("report", "Regenerate the feasibility report (JSON, HTML) of output files");
  sub->add_option("files", opt->files, "Output files (.h5) written by mrac run or batch")->required()->check(CLI::ExistingFile);
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--friction", opt->friction, "Friction coefficient for the verdict (default: the recorded one)");
  sub->footer("Examples:\n  mrac report out/demo_reach_wave.h5\n  mrac report out/*.h5 --friction 0.5");
  sub->callback([opt, &exit_code]() { exit_code = run_report(*opt); });
}

}  // namespace mrac::tool
