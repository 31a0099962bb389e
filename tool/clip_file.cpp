#include "clip_file.hpp"

#include <filesystem>

#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReopenedClip::attr(const char* k) const {
  auto it = file.attributes.find(k);
  return it == file.attributes.end() ? std::string() : it->second;
}

namespace {
// The recorded robot, found again: its config and URDF as recorded (absolute paths since issue 13;
// files written before recorded them as typed, relative to the folder mrac ran in). Where the
// recorded config is gone or was relative, the bundled robot of the same name is used when its
// config has the recorded SHA-256; else the message says to pass --robot.
void findRecordedRobot(ReopenedClip& c) {
  if (fs::is_regular_file(c.robot_arg) && (c.urdf.empty() || fs::is_regular_file(c.urdf))) return;
  const std::string name = c.attr("robot"), sha = c.attr("robot_config_sha256");
  const fs::path bundled = fs::path(MRAC_DEFAULT_ROBOT).parent_path() / name / (name + ".json");
  if (!name.empty() && fs::is_regular_file(bundled) && !sha.empty() && formats::sha256File(bundled.string()) == sha) {
    c.robot_arg = bundled.string();
    c.urdf.clear();  // the bundled config's own URDF
    return;
  }
  throw std::runtime_error(c.path + ": its robot " + (name.empty() ? std::string("(unnamed)") : name) + " was recorded at " +
                           c.robot_arg + (c.urdf.empty() ? "" : " (URDF " + c.urdf + ")") +
                           ", which is not there from this folder, and no bundled robot has its config: pass --robot");
}
}  // namespace

ReopenedClip reopenClip(const std::string& path, const std::string& robot, double friction) {
  ReopenedClip c;
  c.path = path;
  c.file = formats::readClipOutput(path);
  c.params = c.attr("parameters").empty() ? json::object() : json::parse(c.attr("parameters"));
  c.robot_arg = robot.empty() ? c.attr("robot_config") : robot;
  c.urdf = robot.empty() ? c.attr("urdf") : "";
  if (robot.empty()) findRecordedRobot(c);
  c.robot = formats::loadRobot(c.robot_arg, c.urdf);
  if (c.robot.model.nq != c.file.result.q.cols)
    throw std::runtime_error(path + ": recorded for a robot with nq = " + std::to_string(c.file.result.q.cols) + ", " +
                             c.robot_arg + " has nq = " + std::to_string(c.robot.model.nq));
  FeasibilityOptions fo;
  fo.friction_coefficient = friction > 0 ? friction : c.params.value("friction", fo.friction_coefficient);
  c.report = assessFeasibility(c.robot, c.file.result, c.params.value("margin", 0.015), fo);
  json old = c.attr("report").empty() ? json::object() : json::parse(c.attr("report"));
  if (old.contains("ik")) {  // the IK figures are not in the per-step tables: carried over
    const json& ik = old["ik"];
    FeasibilityReport& rep = c.report;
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
  if (old.contains("tasks") && old["tasks"].is_object()) {  // the task mode is not in the tables either
    const json& t = old["tasks"];
    FeasibilityReport& rep = c.report;
    auto text = [&](const char* k) { return t.contains(k) && t[k].is_string() ? t[k].get<std::string>() : std::string(); };
    auto number = [&](const char* k) { return t.contains(k) && t[k].is_number() ? t[k].get<double>() : 0.0; };
    rep.tasks = text("mode");
    rep.tasks_requested = text("requested");
    rep.tasks_reason = text("reason");
    rep.actor_foot_travel = number("actor_foot_travel_m");
    rep.actor_turn = number("actor_turn_rad");
  }
  if (old.contains("trajectory") && old["trajectory"].is_object()) {  // where the clip lies in the output
    const json& t = old["trajectory"];
    auto number = [&](const char* k, double fallback) { return t.contains(k) && t[k].is_number() ? t[k].get<double>() : fallback; };
    c.report.clip_start = number("clip_start_s", 0.0);
    c.report.clip_duration = number("clip_duration_s", 0.0);
    c.report.usable_until = number("usable_until_s", c.report.usable_until);
  }
  // A filter that lost balance: the tables end at the lost step, so the reference statistics past that
  // step come from the recorded report (processMotion wrote them), and markLost states the verdict as
  // processMotion did: a regenerated report must not turn an infeasible clip feasible.
  if (old.contains("lost") && old["lost"].is_object() && old["lost"].value("lost", false)) {
    FeasibilityReport& rep = c.report;
    const json& l = old["lost"];
    auto number = [](const json& o, const char* k, double fallback) {
      return o.contains(k) && o[k].is_number() ? o[k].get<double>() : fallback;
    };
    rep.reference_duration = number(l, "reference_duration_s", 0.0);
    if (old.contains("reference") && old["reference"].is_object()) {
      const json& r = old["reference"];
      rep.reference_time_outside = number(r, "time_outside_s", rep.reference_time_outside);
      rep.reference_max_excursion = number(r, "max_excursion_m", rep.reference_max_excursion);
      rep.reference_time_outside_true = number(r, "time_outside_true_support_s", rep.reference_time_outside_true);
    }
    const std::string why = l.contains("reason") && l["reason"].is_string() ? l["reason"].get<std::string>() : "";
    const json tr = old.contains("trajectory") && old["trajectory"].is_object() ? old["trajectory"] : json::object();
    if (tr.contains("stopped") && tr["stopped"].is_boolean() && tr["stopped"].get<bool>() && number(tr, "usable_until_s", -1) >= 0) {  // the output was brought to rest
      FeasibilityReport lost = rep;
      lost.lost_at = number(l, "at_s", 0.0);
      lost.lost_reason = why;
      markStopped(rep, lost, number(tr, "usable_until_s", 0.0));
    } else {
      markLost(rep, number(l, "at_s", 0.0), why);
    }
    if (old.contains("reasons") && old["reasons"].is_array())  // processMotion's task-mode hint
      for (const json& x : old["reasons"])
        if (x.is_string() && x.get<std::string>().rfind("converted as a whole-body", 0) == 0) rep.reasons.push_back(x.get<std::string>());
  }
  c.report_json = json::parse(formats::reportJson(c.report, c.attr("clip"), c.robot.model.name));
  for (const char* k : {"input", "verify", "closed_loop", "timing_s"})
    if (old.contains(k)) c.report_json[k] = old[k];
  return c;
}

void rewriteOutputs(const ReopenedClip& c, bool rewrite_h5, const std::vector<double>& snapshot_times) {
  const fs::path base = fs::path(c.path).replace_extension("");
  const verify::Verification* v = c.file.verification ? &*c.file.verification : nullptr;
  const verify::ClosedLoopResult* cl = c.file.closed_loop ? &*c.file.closed_loop : nullptr;
  const std::string report_text = c.report_json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  if (rewrite_h5) {
    formats::OutputMetadata meta;
    meta.robot_name = c.attr("robot");
    meta.robot_config = c.attr("robot_config");
    meta.config_sha256 = c.attr("robot_config_sha256");
    meta.urdf_path = c.attr("urdf");
    meta.urdf_sha256 = c.attr("urdf_sha256");
    meta.clip_path = c.attr("clip");
    meta.clip_sha256 = c.attr("clip_sha256");
    meta.parameters_json = c.attr("parameters");
    meta.report_json = report_text;
    formats::writeHdf5(c.path, c.robot, c.file.result, meta, v, cl);
  }
  formats::writeFileAtomic(base.string() + ".report.json", report_text);
  formats::writeFileAtomic(base.string() + ".html",
                           formats::htmlReport(c.robot, c.file.result, c.report, fs::path(c.attr("clip")).filename().string(), v, cl,
                                               snapshot_times));
}

}  // namespace mrac::tool
