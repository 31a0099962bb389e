#include "run_settings.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/json_error_line.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

void addRunFlags(CLI::App* sub, RunSettings& s) {
  sub->add_option("--robot", s.robot, "Robot directory or config JSON")->capture_default_str();
  sub->add_option("--urdf", s.urdf, "Use this URDF instead of the one the robot config names");
  sub->add_option("--rate", s.rate, "Control rate of the output [Hz]")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--speed", s.speed, "Replay speed of the clip (2 = twice as fast)")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--tasks", s.tasks,
                  "Task specification: upper-body (the paper's: feet planted, torso over them, arms relative to the trunk), "
                  "whole-body (the torso follows the actor's pelvis) or auto (upper-body when the actor's feet move)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "upper-body", "whole-body"}));
  sub->add_option("--margin", s.margin, "Safety margin of the support polygon [m]")->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--modification", s.modification, "Acceleration modification: exact or paper")
      ->capture_default_str()->check(CLI::IsMember({"exact", "paper"}));
  sub->add_option("--distribution", s.distribution, "Force distribution: auto, geometric or optimised (Ipopt)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "geometric", "optimised"}));
  sub->add_option("--skip-frames", s.skip_frames, "Drop this many frames at the start (a T-pose)")->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--units", s.units, "Metres per length unit of the clip (0: from the file)")->capture_default_str();
  sub->add_option("--asf", s.asf, "ASF skeleton of an AMC clip (default: found beside it)");
  sub->add_option("--amc-rate", s.amc_rate, "Frame rate of AMC clips [Hz]")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--friction", s.friction, "Friction coefficient the feet may use")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--collision-margin", s.collision_margin, "Self-collision clearance kept by the IK [m]")->capture_default_str();
  sub->add_flag("--no-collision", s.no_collision, "Turn self-collision avoidance off");
  sub->add_option("--landmark-smoothing", s.landmark_smoothing, "Gaussian pre-filter of the retargeted landmarks, sigma [s] (0 = none)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--json-trajectory", s.json_trajectory, "Also write the trajectory as JSON (large: the .h5 holds the same): no, yes, auto (clips under 60 s)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "yes", "no"}));
  sub->add_flag("--csv-effort", s.csv_effort, "robot.csv: also the joint torques (<joint>_effort, N m)");
  sub->add_flag("--csv-base", s.csv_base, "robot.csv: also the floating base pose (base_x..z in m, base_qw..qz)");
  sub->add_flag("--verify", s.verify, "Replay the output and the unfiltered reference in MuJoCo with contacts (docs/verify.md)");
  addVerifyFlags(sub, s.sim);
  sub->add_option("--params", s.params_file, "JSON file of parameters (keys as the flags: rate, speed, margin, ...)");
}

void applyParamsFile(CLI::App* sub, RunSettings& s) {
  if (s.params_file.empty()) return;
  // A parameter file is a few hundred bytes: a regular file, never more than 1 MiB read.
  constexpr size_t kMaxBytes = 1u << 20;
  std::string text, error;
  if (!formats::readRegularFile(s.params_file, kMaxBytes, text, error))
    throw ParamsError(s.params_file + ": cannot read the parameter file: " + error + " (at most 1 MiB)");
  applyParamsText(sub, s, text, s.params_file);
}

void applyParamsText(CLI::App* sub, RunSettings& s, const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ParamsError(source + ": line " + std::to_string(formats::jsonErrorLine(text, e.byte, e.what())) + ": malformed JSON: " + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number beyond double (1e999)
    throw ParamsError(source + ": line " + std::to_string(formats::jsonErrorLine(text, 0, e.what())) + ": malformed JSON: " + e.what());
  }
  if (!j.is_object()) throw ParamsError(source + ": expected a JSON object of parameters");
  for (const auto& [key, value] : j.items()) {
    std::string flag = "--" + key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    CLI::Option* opt = sub->get_option_no_throw(flag);
    // Only long flags: "--" + "-rate" or a positional name must not match.
    if (!opt || key.empty() || key[0] == '-' || key[0] == '_' || !opt->check_lname(flag.substr(2)))
      throw ParamsError(source + ": unknown parameter '" + key + "'");
    if (opt->count() > 0 || flag == "--params") continue;  // the command line wins
    if (!value.is_string() && !value.is_number() && !value.is_boolean())
      throw ParamsError(source + ": parameter '" + key + "': expected a string, number or boolean, got " + value.type_name());
    std::string text_value = value.is_string() ? value.get<std::string>() : value.dump();
    if (value.is_boolean()) text_value = value.get<bool>() ? "true" : "false";
    try {
      opt->clear();
      opt->add_result(text_value);
      opt->run_callback();
    } catch (const CLI::Error& e) {
      throw ParamsError(source + ": parameter '" + key + "': " + e.what());
    }
  }
}

std::string settingsJson(const RunSettings& s) {
  json j = {{"robot", s.robot}, {"urdf", s.urdf}, {"rate", s.rate}, {"speed", s.speed}, {"tasks", s.tasks}, {"margin", s.margin},
            {"modification", s.modification}, {"distribution", s.distribution}, {"skip_frames", s.skip_frames},
            {"units", s.units}, {"asf", s.asf}, {"amc_rate", s.amc_rate}, {"friction", s.friction},
            {"collision_margin", s.collision_margin}, {"no_collision", s.no_collision},
            {"landmark_smoothing", s.landmark_smoothing}};
  if (s.csv_effort) j["csv_effort"] = true;  // only when set, as verify: earlier outputs keep their hash
  if (s.csv_base) j["csv_base"] = true;
  if (s.verify)  // only then: outputs of runs without it keep their parameter hash
    j["verify"] = {{"pd_bandwidth", s.sim.pd_bandwidth}, {"pd_leg_bandwidth", s.sim.pd_leg_bandwidth},
                   {"sim_timestep", s.sim.sim_timestep}, {"slip_limit", s.sim.slip_limit},
                   {"sim_contact_timeconst", s.sim.contact_timeconst}};
  return j.dump(-1, ' ', false, json::error_handler_t::replace);  // a non-UTF-8 path must not throw
}

PipelineOptions pipelineOptions(const RunSettings& s) {
  PipelineOptions o;
  o.speed = s.speed;
  parseTaskMode(s.tasks, o.retarget.tasks);  // checked by the flag (IsMember)
  o.ik.rate = s.rate;
  o.ik.collision_margin = s.collision_margin;
  o.ik.collision_avoidance = !s.no_collision;
  o.ik.landmark_smoothing = s.landmark_smoothing;
  o.filter.support_margin = s.margin;
  o.filter.modification = s.modification == "paper" ? ModificationMode::Paper : ModificationMode::Exact;
  o.filter.distribution = s.distribution == "geometric"   ? DistributionMode::Geometric
                          : s.distribution == "optimised" ? DistributionMode::Optimised
                                                          : DistributionMode::Auto;
  o.feasibility.friction_coefficient = s.friction;
  return o;
}

formats::ClipReadOptions clipReadOptions(const RunSettings& s) {
  formats::ClipReadOptions ro;
  ro.asf = s.asf;
  ro.metres_per_unit = s.units;
  ro.skip_frames = s.skip_frames;
  ro.amc_rate = s.amc_rate;
  return ro;
}

ClipPaths clipPaths(const std::string& dir, const std::string& name) {
  const fs::path b = fs::path(dir) / name;
  return {b.string() + ".h5", b.string() + ".report.json", b.string() + ".html", b.string() + ".robot.csv",
          b.string() + ".trajectory.json"};
}

namespace {
// The header says what the rows are and whether they are safe to play to the end (docs/formats.md).
std::string robotCsv(const Model& m, const ClipResult& r, const FeasibilityReport& rep, const RunSettings& s) {
  std::ostringstream o;
  o.precision(9);
  o << "# mrac " << MRAC_VERSION << " robot trajectory, robot " << m.name << ", " << r.rate
    << " Hz, joints in URDF order (docs/formats.md)\n";
  o << "# units: time s; joint positions rad (m for prismatic joints); velocities rad/s (m/s)";
  if (s.csv_effort) o << "; efforts N m (N)";
  if (s.csv_base) o << "; base position m and orientation quaternion w x y z, in the world frame (z up, soles on the floor)";
  o << "\n";
  const bool moving = rep.end_speed >= 1e-3;
  o << "# status: "
    << (moving ? "ends moving (balance was lost and no stop kept it): do not play past usable_until_s"
               : rep.stopped ? "stopped (balance is lost later in the clip: the rows follow the clip until usable_until_s, then come "
                               "to rest and return to standing)"
                             : "complete (the whole clip, from and back to the standing posture at rest)")
    << "\n";
  o << "# usable_until_s: " << rep.usable_until << "\n";
  o << "time";
  for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)];
  for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)] << "_vel";
  if (s.csv_effort)
    for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)] << "_effort";
  if (s.csv_base) o << ",base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz";
  o << "\n";
  for (int i = 0; i < r.steps(); ++i) {
    o << r.time(i, 0);
    for (int j : m.source_joint_order) o << "," << r.q(i, 7 + j);
    for (int j : m.source_joint_order) o << "," << r.v(i, 6 + j);
    if (s.csv_effort)
      for (int j : m.source_joint_order) o << "," << r.tau(i, 6 + j);
    if (s.csv_base)  // q = [p_WB (3), quaternion w x y z (4), joints] (docs/notation.md)
      for (int c = 0; c < 7; ++c) o << "," << r.q(i, c);
    o << "\n";
  }
  return o.str();
}
}  // namespace

void writeClipOutputs(const ClipPaths& p, const Robot& robot, const ClipOutput& out, const ClipInputs& in,
                      const RunSettings& s, const verify::Verification* v) {
  const std::string name = fs::path(in.clip_path).filename().string();
  json report = json::parse(formats::reportJson(out.report, in.clip_path, robot.model.name));
  report["input"] = {{"clip", in.clip_path}, {"clip_sha256", in.clip_sha256}, {"parameters", json::parse(in.params_json)},
                     {"parameters_sha256", in.params_sha256}};
  report["timing_s"] = {{"retarget", out.seconds_retarget}, {"ik", out.seconds_ik}, {"filter", out.seconds_filter}};
  if (v) {
    report["verify"] = json::parse(formats::verificationJson(*v));
    report["verify"]["scope"] = replayScope(*v, out.report, out.result.rate);
    report["timing_s"]["verify"] = v->filtered.wall_seconds + (v->has_reference ? v->reference.wall_seconds : 0.0);
  }
  const std::string report_text = report.dump(2, ' ', false, json::error_handler_t::replace) + "\n";

  formats::OutputMetadata meta;
  meta.robot_name = robot.model.name;
  // Absolute paths: report and verify find the robot again from any folder (clip_file.cpp).
  meta.robot_config = fs::absolute(formats::robotConfigPath(s.robot)).lexically_normal().string();
  meta.urdf_path = fs::absolute(robot.model.source).lexically_normal().string();
  meta.urdf_sha256 = formats::sha256File(robot.model.source);
  meta.config_sha256 = formats::sha256File(meta.robot_config);
  meta.clip_path = in.clip_path;
  meta.clip_sha256 = in.clip_sha256;
  meta.parameters_json = in.params_json;
  meta.report_json = report_text;
  // The report JSON is written last: its presence marks a finished clip (batch resume).
  formats::writeHdf5(p.h5, robot, out.result, meta, v);
  formats::writeFileAtomic(p.html, formats::htmlReport(robot, out.result, out.report, name, v));
  formats::writeFileAtomic(p.csv, robotCsv(robot.model, out.result, out.report, s));
  const bool small = out.result.steps() / out.result.rate < 60.0;
  if (s.json_trajectory == "yes" || (s.json_trajectory == "auto" && small))
    formats::writeFileAtomic(p.json, formats::trajectoryJson(robot.model, out.result));
  else if (std::error_code ec; !fs::remove(p.json, ec) && ec)  // an earlier run's would describe another output
    throw formats::OutputError(p.json + ": cannot remove the earlier trajectory JSON: " + ec.message());
  formats::writeFileAtomic(p.report, report_text);
}

bool outputsMatch(const ClipPaths& p, const ClipInputs& in) {
  for (const std::string& f : {p.h5, p.report, p.html, p.csv})
    if (!fs::exists(f)) return false;
  std::ifstream r(p.report);
  try {
    const json j = json::parse(r);
    return j.at("input").at("clip_sha256") == in.clip_sha256 && j.at("input").at("parameters_sha256") == in.params_sha256;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace mrac::tool
