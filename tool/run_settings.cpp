#include "run_settings.hpp"

#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "flag_bounds.hpp"
#include "mrac/formats/export.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/json_error_line.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/report_reader.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_csv.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/row_spill_file.hpp"
#include "mrac/formats/sha256.hpp"
#include "mrac/formats/skeleton_map.hpp"
#include "mrac/formats/smpl_reader.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

void addRunFlags(CLI::App* sub, RunSettings& s) {
  // Every numeric flag has a range (docs/cli.md) and says why a value outside it is refused.
  sub->add_option("--robot", s.robot, "Robot by name (mrac robots lists them), directory or config JSON")
      ->capture_default_str();
  sub->add_option("--urdf", s.urdf, "Use this URDF instead of the one the robot config names");
  sub->add_option("--rate", s.rate, "Control rate of the output [Hz]")
      ->capture_default_str()
      ->check(bounded(
          50, 2000, "Hz",
          "a control step longer than 20 ms is too coarse for the filter: its discretisation alone loses balance "
          "(the demo clip, feasible as is at 200 Hz, is lost at 20 Hz)",
          "no robot controller runs faster, and the computation and the outputs grow with the rate (about 3.7 kB of "
          "memory per step)"));
  sub->add_option("--speed", s.speed, "Replay speed of the clip (2 = twice as fast)")
      ->capture_default_str()
      ->check(
          bounded(0.01, 100, "",
                  "slower than a hundredth the clip becomes a hundred times longer (control steps grow as 1 / speed)",
                  "faster than a hundred times leaves less than a control step between mocap frames"));
  sub->add_option(
         "--tasks", s.tasks,
         "Task specification: upper-body (the paper's: feet planted, torso over them, arms relative to the trunk), "
         "whole-body (the torso follows the actor's pelvis), stepping (the feet step: footholds from the actor's "
         "contact phases, the filter on the changing support; docs/stepping.md) or auto (upper-body when the "
         "actor's feet move)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "upper-body", "whole-body", "stepping"}));
  sub->add_option("--margin", s.margin,
                  "Safety margin of the support polygon [m] (default: the robot config's support_margin_fraction "
                  "of its sole's length, else 0.015)")
      ->check(bounded(0, 0.1, "m", "a negative margin lets the ZMP leave the sole",
                      "a margin of more than 10 cm is wider than any robot's half sole"));
  sub->add_option("--modification", s.modification, "Acceleration modification: exact or paper")
      ->capture_default_str()
      ->check(CLI::IsMember({"exact", "paper"}));
  sub->add_option("--distribution", s.distribution, "Force distribution: auto, geometric or optimised (Ipopt)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "geometric", "optimised"}));
  sub->add_option("--preview", s.preview,
                  "Torso preview (beyond the paper, docs/filter.md): off (the paper's time-local filter alone), "
                  "auto (planned when the filter alone loses balance or leaves a foot unloaded, kept when it then "
                  "balances with less unloading) or on (always)")
      ->capture_default_str()
      ->check(CLI::IsMember({"off", "auto", "on"}));
  sub->add_option(
         "--yaw-limit", s.yaw_limit,
         "Keep the ground wrench's vertical moment within what friction lets the feet carry, by turning "
         "the torso and sharing it between the feet (beyond the paper, docs/filter.md): on, or off (the paper)")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  sub->add_option("--timing", s.timing,
                  "Clip timing: clip (as recorded, times --speed) or froude (retimed for the robot's size, "
                  "t * sqrt(l_robot / l_actor) with l the leg lengths; beyond the paper)")
      ->capture_default_str()
      ->check(CLI::IsMember({"clip", "froude"}));
  sub->add_option("--skip-frames", s.skip_frames, "Drop this many frames at the start (a T-pose)")
      ->capture_default_str()
      ->transform(bounded(0, kMaxClipFrames, "frames", "a frame count cannot be negative",
                          "no clip has more frames (the readers' limit)", true));
  sub->add_option("--units", s.units, "Metres per length unit of the clip (0: from the file)")
      ->capture_default_str()
      ->check(bounded(1e-5, 100, "m",
                      "a length unit must be positive (0 takes it from the file); 1e-5 is a hundredth of a millimetre",
                      "a length unit over 100 m is no mocap unit (1 = metres, 0.01 = cm, 0.0254 = inches)", false,
                      "from the file"));
  sub->add_option("--asf", s.asf, "ASF skeleton of an AMC clip (default: found beside it)");
  sub->add_option("--skeleton-map", s.skeleton_map,
                  "JSON map of the clip's skeleton: landmark -> joint name or list of names, over the naming "
                  "tables (docs/mocap.md; mrac formats lists the tables)");
  sub->add_option("--body-model", s.body_model,
                  "SMPL, SMPL-H or SMPL-X body model .npz of AMASS / SMPL-family .npz clips (your own download: "
                  "docs/mocap.md)");
  sub->add_option("--amc-rate", s.amc_rate, "Frame rate of AMC clips [Hz]")
      ->capture_default_str()
      ->check(bounded(1, 2000, "Hz", "a frame rate below 1 Hz is no motion capture",
                      "no motion capture system records faster"));
  sub->add_option("--friction", s.friction, "Friction coefficient the feet may use")
      ->capture_default_str()
      ->check(bounded(0.01, 5, "", "a foot without friction cannot carry any horizontal force",
                      "no sole on a floor grips five times its load"));
  sub->add_option("--collision-margin", s.collision_margin, "Self-collision clearance kept by the IK [m]")
      ->capture_default_str()
      ->check(bounded(
          0, 0.09, "m", "a negative clearance lets the links interpenetrate",
          "the IK acts on capsule pairs closer than 0.1 m (IkOptions::collision_influence): the clearance it keeps "
          "must be less"));
  sub->add_flag("--no-collision", s.no_collision, "Turn self-collision avoidance off");
  sub->add_option("--landmark-smoothing", s.landmark_smoothing,
                  "Gaussian pre-filter of the retargeted landmarks, sigma [s] (0 = none)")
      ->capture_default_str()
      ->check(bounded(
          0, 0.5, "s", "a width cannot be negative (0 = none)",
          "a wider pre-filter blurs the motion itself (the default is 0.04 s) and its window, 6 sigma of frames, grows "
          "without bound"));
  sub->add_option("--json-trajectory", s.json_trajectory,
                  "Also write the trajectory as JSON (large: the .h5 holds the same): no, yes, auto (clips under 60 s)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "yes", "no"}));
  sub->add_flag("--csv-effort", s.csv_effort, "robot.csv: also the joint torques (<joint>_effort, N m)");
  sub->add_flag("--csv-base", s.csv_base, "robot.csv: also the floating base pose (base_x..z in m, base_qw..qz)");
  sub->add_flag("--verify", s.verify,
                "Replay the output and the unfiltered reference in MuJoCo with contacts (docs/verify.md)");
  addVerifyFlags(sub, s.sim);
  sub->add_option(
         "--export", s.exports,
         "Also export the output beside the .h5 (repeatable; docs/formats.md \"Exports\", as mrac export): npz "
         "(GMR-style NAME.npz), mujoco (qpos/qvel NAME.mujoco.npz and its MJCF NAME.mujoco.xml), ros2 "
         "(JointTrajectory NAME.ros2.yaml and NAME.ros2.base_path.yaml)")
      ->allow_extra_args(false)
      ->check(CLI::IsMember(formats::exportFormats()));
  sub->add_option("--output-fps", s.output_fps,
                  "Rate of the exports (Hz), resampled from the filtered output (default: the control rate --rate)")
      ->check(bounded(1, formats::kMaxExportFps, "Hz", "fewer than one frame a second cannot follow a motion",
                      "above the closed loop's 1 kHz control rate the rows only interpolate"));
  sub->add_flag("--clip-only", s.clip_only,
                "The exports only from clip_start to usable_until: without the lead-in from standing and the return "
                "to standing");
  sub->add_flag("--link-poses", s.link_poses,
                "Also record every link's world pose at every step in the .h5 (links/: position, orientation w x y "
                "z; 7 doubles per link and step, +74 % on the demo clip's file)");
  sub->add_option("--params", s.params_file, "JSON file of parameters (keys as the flags: rate, speed, margin, ...)");
  if (sub->get_name() == "run")  // batch has its own progress bar (clips); a clip's steps are run's
    sub->add_option("--progress", s.progress,
                    "Progress of the IK and the filter on stderr: auto (when stderr is a terminal), yes, no")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "yes", "no"}));
  else
    s.progress = "no";
}

namespace {
// The progress line of `mrac run` on stderr: phase, steps, percentage, elapsed time and the phase's ETA,
// rewritten in place (\r) at most 5 times a second; on "auto" nothing for a clip done within a second.
std::function<void(const char*, int, int)> progressPrinter(bool always) {
  struct State {
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now(), phase_t0 = t0, last{};
    std::string phase;
    bool shown = false, finished = false;
  };
  auto st = std::make_shared<State>();
  return [st, always](const char* phase, int done, int total) {
    using clock = std::chrono::steady_clock;
    const clock::time_point now = clock::now();
    if (st->phase != phase) {
      st->phase = phase;
      st->phase_t0 = now;
      st->shown = st->finished = false;
    }
    const bool end = done >= total;
    if (st->finished || (!end && now - st->last < std::chrono::milliseconds(200))) return;
    const double elapsed = std::chrono::duration<double>(now - st->t0).count();
    if (!always && !st->shown && elapsed < 1.0) return;
    if (end && !st->shown && !always) return;  // auto: a phase that never showed needs no last line
    st->last = now;
    const double phase_s = std::chrono::duration<double>(now - st->phase_t0).count();
    const double eta = done > 0 ? phase_s / done * (total - done) : 0.0;
    std::fprintf(stderr, "\rmrac run: %s %d/%d steps (%.0f%%), %.1f s elapsed, %s %.0f s   ", phase, done, total,
                 total > 0 ? 100.0 * done / total : 100.0, elapsed, end ? "done in" : "ETA", end ? phase_s : eta);
    st->shown = true;
    if (end) {
      std::fputc('\n', stderr);
      st->finished = true;
    }
    std::fflush(stderr);
  };
}
}  // namespace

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
    throw ParamsError(source + ": line " + std::to_string(formats::jsonErrorLine(text, e.byte, e.what())) +
                      ": malformed JSON: " + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number beyond double (1e999)
    throw ParamsError(source + ": line " + std::to_string(formats::jsonErrorLine(text, 0, e.what())) +
                      ": malformed JSON: " + e.what());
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
    // A repeatable flag (--export) takes a list of strings too: one result for each.
    const bool list = flag == "--export" && value.is_array();
    if (list) {
      for (const auto& x : value)
        if (!x.is_string())
          throw ParamsError(source + ": parameter '" + key + "': expected a string or a list of strings, got a " +
                            x.type_name() + " in the list");
    } else if (!value.is_string() && !value.is_number() && !value.is_boolean()) {
      throw ParamsError(source + ": parameter '" + key + "': expected a string, number or boolean" +
                        (flag == "--export" ? std::string(" (or a list of strings)") : "") + ", got " +
                        value.type_name());
    }
    std::string text_value = value.is_string() ? value.get<std::string>() : value.dump();
    if (value.is_boolean()) text_value = value.get<bool>() ? "true" : "false";
    try {
      opt->clear();
      if (list)
        for (const auto& x : value) opt->add_result(x.get<std::string>());
      else
        opt->add_result(text_value);
      opt->run_callback();
    } catch (const CLI::Error& e) {
      throw ParamsError(source + ": parameter '" + key + "': " + e.what());
    }
  }
}

std::string settingsJson(const RunSettings& s) {
  json j = {{"robot", s.robot},
            {"urdf", s.urdf},
            {"rate", s.rate},
            {"speed", s.speed},
            {"tasks", s.tasks},
            {"margin", s.margin},
            {"modification", s.modification},
            {"distribution", s.distribution},
            {"preview", s.preview},
            {"skip_frames", s.skip_frames},
            {"units", s.units},
            {"asf", s.asf},
            {"amc_rate", s.amc_rate},
            {"friction", s.friction},
            {"collision_margin", s.collision_margin},
            {"no_collision", s.no_collision},
            {"landmark_smoothing", s.landmark_smoothing}};
  if (!s.skeleton_map.empty()) {  // only when given, as csv_effort: the map's bytes by their hash
    j["skeleton_map"] = s.skeleton_map;
    j["skeleton_map_sha256"] = s.skeleton_map_sha256;
  }
  if (!s.body_model.empty()) {  // only when given, as skeleton_map
    j["body_model"] = s.body_model;
    j["body_model_sha256"] = s.body_model_sha256;
  }
  // Only when on: an output made with it off has the hash of one made before the option (off then).
  if (s.yaw_limit != "off") j["yaw_limit"] = s.yaw_limit;
  if (s.csv_effort) j["csv_effort"] = true;  // only when set, as verify: earlier outputs keep their hash
  if (s.csv_base) j["csv_base"] = true;
  if (s.link_poses) j["link_poses"] = true;  // only when set: earlier outputs keep their hash
  if (s.json_trajectory != "no") j["json_trajectory"] = s.json_trajectory;
  if (s.timing != "clip")
    j["timing"] = s.timing;  // only when asked: earlier outputs keep their hash  // only when asked, as csv_effort
  if (!s.exports.empty()) {  // only then, as verify: a change of the exports makes the clip again (batch)
    j["export"] = s.exports;
    if (s.output_fps > 0) j["output_fps"] = s.output_fps;
    if (s.clip_only) j["clip_only"] = true;
  }
  if (s.verify)  // only then: outputs of runs without it keep their parameter hash
    j["verify"] = {{"pd_bandwidth", s.sim.pd_bandwidth},
                   {"pd_leg_bandwidth", s.sim.pd_leg_bandwidth},
                   {"sim_timestep", s.sim.sim_timestep},
                   {"slip_limit", s.sim.slip_limit},
                   {"sim_contact_timeconst", s.sim.contact_timeconst},
                   {"sim_step_check", s.sim.sim_step_check}};
  return j.dump(-1, ' ', false, json::error_handler_t::replace);  // a non-UTF-8 path must not throw
}

void loadSkeletonMap(RunSettings& s) {
  s.skeleton_map_loaded = {};
  s.skeleton_map_sha256.clear();
  if (s.skeleton_map.empty()) return;
  std::string text;
  s.skeleton_map_loaded = formats::readSkeletonMapFile(s.skeleton_map, &text);
  s.skeleton_map_sha256 = formats::sha256Hex(text);
}

void resolveRobotDefaults(RunSettings& s, const Robot& robot) {
  if (s.margin < 0) s.margin = robotSupportMargin(robot.config);
}

void loadBodyModel(RunSettings& s) {
  s.body_model_loaded.reset();
  s.body_model_sha256.clear();
  if (s.body_model.empty()) return;
  if (const std::string why = formats::notRegularFileReason(s.body_model); !why.empty())
    throw std::runtime_error(s.body_model + ": " + why);
  s.body_model_loaded = std::make_shared<const formats::SmplModel>(formats::readSmplModelFile(s.body_model));
  s.body_model_sha256 = formats::sha256File(s.body_model);
}

PipelineOptions pipelineOptions(const RunSettings& s) {
  PipelineOptions o;
  o.speed = s.speed;
  o.retarget.skeleton_map = s.skeleton_map_loaded;
  parseTaskMode(s.tasks, o.retarget.tasks);  // checked by the flag (IsMember)
  o.ik.rate = s.rate;
  o.ik.collision_margin = s.collision_margin;
  o.ik.collision_avoidance = !s.no_collision;
  o.ik.landmark_smoothing = s.landmark_smoothing;
  o.filter.support_margin = s.margin >= 0 ? s.margin : kDefaultSupportMargin;  // resolved by then
  o.filter.modification = s.modification == "paper" ? ModificationMode::Paper : ModificationMode::Exact;
  o.filter.distribution = s.distribution == "geometric"   ? DistributionMode::Geometric
                          : s.distribution == "optimised" ? DistributionMode::Optimised
                                                          : DistributionMode::Auto;
  o.preview = parsePreviewMode(s.preview);  // checked by the flag (IsMember)
  o.froude_timing = s.timing == "froude";
  o.feasibility.friction_coefficient = s.friction;
  o.filter.friction = s.yaw_limit == "on" ? s.friction : 0.0;
  if (s.progress == "yes" || (s.progress == "auto" && ::isatty(STDERR_FILENO)))
    o.progress = progressPrinter(s.progress == "yes");
  return o;
}

std::string existingFolderOf(const std::string& dir) {
  std::error_code ec;
  for (fs::path p = fs::absolute(dir.empty() ? "." : dir, ec).lexically_normal(); !p.empty(); p = p.parent_path()) {
    if (fs::is_directory(p, ec)) return p.string();
    if (p == p.parent_path()) break;
  }
  return ".";
}

formats::ClipReadOptions clipReadOptions(const RunSettings& s) {
  formats::ClipReadOptions ro;
  ro.asf = s.asf;
  ro.metres_per_unit = s.units;
  ro.skip_frames = s.skip_frames;
  ro.amc_rate = s.amc_rate;
  ro.body_model = s.body_model;
  ro.body_model_loaded = s.body_model_loaded;
  return ro;
}

ClipPaths clipPaths(const std::string& dir, const std::string& name, const std::vector<std::string>& exports) {
  const fs::path b = fs::path(dir) / name;
  ClipPaths p;
  p.h5 = b.string() + ".h5";
  p.report = b.string() + ".report.json";
  p.html = b.string() + ".html";
  p.csv = b.string() + ".robot.csv";
  p.json = b.string() + ".trajectory.json";
  for (const std::string& f : exports)
    if (std::none_of(p.exports.begin(), p.exports.end(), [&](const auto& e) { return e.first == f; }))
      p.exports.emplace_back(f, formats::exportPathBeside(p.h5, f));  // --export npz --export npz: once
  return p;
}

std::vector<std::string> ClipPaths::exportFiles() const {
  std::vector<std::string> files;
  for (const auto& [format, file] : exports)
    for (const std::string& f : formats::exportFiles(file, format)) files.push_back(f);
  return files;
}

void writeClipOutputs(const ClipPaths& p, const Robot& robot, const ClipOutput& out, const ClipInputs& in,
                      const RunSettings& s, const verify::Verification* v) {
  const std::string name = fs::path(in.clip_path).filename().string();
  ClipReport report;
  report.feasibility = out.report;
  report.clip = in.clip_path;
  report.robot = robot.model.name;
  ClipInput& input = report.input.emplace();
  input.clip = in.clip_path;
  input.clip_sha256 = in.clip_sha256;
  input.parameters_json = in.params_json;
  input.parameters_sha256 = in.params_sha256;
  // An AMC clip's skeleton is a second input: the ASF used (--asf, or the one found beside the clip),
  // its resolved path and its SHA-256 (issue 13: a wrong --asf must be visible in the outputs).
  if (fs::path(in.clip_path).extension() == ".amc" || fs::path(in.clip_path).extension() == ".AMC") {
    std::error_code ec;
    const std::string asf = s.asf.empty() ? formats::asfFor(in.clip_path) : s.asf;
    const fs::path resolved = fs::weakly_canonical(fs::absolute(asf, ec), ec);
    input.asf = ec ? asf : resolved.string();
    input.asf_sha256 = formats::sha256File(asf);
  }
  ClipTimings& timing = report.timing.emplace();
  timing.retarget = out.seconds_retarget;
  timing.ik = out.seconds_ik;
  timing.filter = out.seconds_filter;
  if (v) {
    report.verify_json = formats::verificationJson(*v, replayScope(*v, out.report, out.result.rate));
    timing.verify = v->filtered.wall_seconds + (v->has_reference ? v->reference.wall_seconds : 0.0);
  }
  const std::string report_text = formats::reportJson(report);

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
  meta.link_poses = s.link_poses;
  // The report JSON is written last: its presence marks a finished clip (batch resume).
  formats::writeHdf5(p.h5, robot, out.result, meta, v);
  if (!p.exports.empty()) {  // from the record just written to the .h5, as mrac export would read it back
    formats::ExportMotion m;
    try {
      m = formats::exportMotion(out.result, out.report, s.output_fps);
      if (s.clip_only) formats::cutToClip(m);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(p.h5 + ": the exports: " + e.what());
    }
    for (const auto& [format, file] : p.exports) formats::writeExport(format, file, robot, s.robot, s.urdf, m);
  }
  const ClipResult& r = out.result;
  if (r.sink)  // streamed: the page's rows from the .h5 just written (page_record.hpp), the same page
    formats::writeHtmlReportFromOutput(p.html, robot, p.h5, r, out.report, name, &out.actor);
  else
    formats::writeHtmlReport(p.html, robot, r, out.report, name, v, nullptr, {}, &out.actor);
  if (r.v.rows() == r.steps() && (!s.csv_effort || r.tau.rows() == r.steps()))
    formats::writeRobotCsvFile(p.csv, robot.model, r, out.report, {s.csv_effort, s.csv_base});
  else  // streamed without v (and tau): from the .h5 just written, a block at a time, the same characters
    formats::writeRobotCsvFileFromOutput(p.csv, robot.model, p.h5, r.rate, out.report, {s.csv_effort, s.csv_base});
  const bool small = r.steps() / r.rate < 60.0;
  if (s.json_trajectory == "yes" || (s.json_trajectory == "auto" && small)) {
    if (r.a.rows() == r.steps() && r.tau.rows() == r.steps())
      formats::writeTrajectoryJsonFile(p.json, robot.model, r);
    else  // streamed without a and tau (streamRecord): from the .h5 just written, the same values
      formats::writeTrajectoryJsonFile(p.json, robot.model, formats::readClipOutput(p.h5).result);
  } else if (std::error_code ec; !fs::remove(p.json, ec) && ec)  // an earlier run's would describe another output
    throw formats::OutputError(p.json + ": cannot remove the earlier trajectory JSON: " + ec.message());
  formats::writeFileAtomic(p.report, report_text);
}

void streamRecord(PipelineOptions& o, const std::string& h5, const Robot& robot, const RunSettings& s) {
  if (s.verify) return;
  // The exports read q, v, a and tau; the page, robot.csv and the trajectory JSON read the .h5 back
  // (writeClipOutputs: the JSON for an output under 60 s, or --json-trajectory yes).
  formats::StreamKeep keep;
  keep.q = keep.v = keep.a = keep.tau = !s.exports.empty();
  o.record_sink = formats::hdf5RecordSinks(h5, robot, s.link_poses, keep);
  // The IK's trajectory in an unnamed file beside the output (not in memory: 1 kB per control step).
  o.trajectory_spill = formats::fileRowSpills(fs::path(h5).parent_path().string());
}

bool outputsMatch(const ClipPaths& p, const ClipInputs& in) {
  for (const std::string& f : {p.h5, p.report, p.html, p.csv})
    if (!fs::exists(f)) return false;
  for (const std::string& f : p.exportFiles())  // an export missing (deleted, or asked for now): not done
    if (!fs::exists(f)) return false;
  const std::optional<ClipInput> input = formats::recordedInput(p.report);
  if (!input) return false;
  try {
    // An AMC clip's ASF is an input too: edited since (or gone), the clip is redone.
    if (!input->asf_sha256.empty() && formats::sha256File(input->asf) != input->asf_sha256) return false;
  } catch (const std::exception&) {
    return false;
  }
  return input->clip_sha256 == in.clip_sha256 && input->parameters_sha256 == in.params_sha256;
}

long controlSteps(const SkeletonMotion& motion, const RunSettings& s) {
  const ik::IkOptions ik = pipelineOptions(s).ik;
  const double duration = motion.rate > 0 && motion.num_frames > 1 ? (motion.num_frames - 1) / motion.rate : 0.0;
  // The clip and what the IK adds around it: lead-in and its ramp, lead-out, and at most the longest
  // return to standing and the hold (docs/ik.md).
  const double ends =
      ik.lead_in + ik.lead_in_ramp + ik.lead_out + (ik.return_to_standing ? ik::Ends().return_max + ik.hold : 0.0);
  const double steps = std::floor((duration / s.speed + ends) * s.rate) + 1;
  return steps < 1e18 ? static_cast<long>(steps) : std::numeric_limits<long>::max();
}

void checkClipWorkload(const SkeletonMotion& motion, const RunSettings& s) {
  const long steps = controlSteps(motion, s);
  const double duration = motion.rate > 0 && motion.num_frames > 1 ? (motion.num_frames - 1) / motion.rate : 0.0;
  const std::string made = motion.source + ": " + boundText(duration) + " s of motion at --speed " +
                           boundText(s.speed) +
                           " (plus the lead-in, the lead-out and the return to standing) at --rate " +
                           boundText(s.rate) + " Hz makes " + std::to_string(steps) + " control steps";
  if (steps > kMaxControlSteps)
    throw std::invalid_argument(
        made + ", over the ceiling of " + std::to_string(kMaxControlSteps) +
        " (each about 5.5 kB of disk in the output's folder, and with --verify or --tasks stepping 3.7 kB of memory): "
        "raise --speed, lower --rate, or cut the clip");
  if (s.landmark_smoothing > 0 && motion.rate > 0) {
    const double window =
        std::min<double>(motion.num_frames, 2 * std::ceil(3 * s.landmark_smoothing * motion.rate * s.speed) + 1);
    const double work = window * motion.num_frames;
    if (work > kMaxSmoothingWork)
      throw std::invalid_argument(
          motion.source + ": " + std::to_string(motion.num_frames) + " frames at " + boundText(motion.rate) +
          " Hz, replayed at --speed " + boundText(s.speed) + " with --landmark-smoothing " +
          boundText(s.landmark_smoothing) + " s, make a pre-filter window of " + boundText(window) +
          " frames: " + boundText(work) + " frame-window products, over the ceiling of " +
          boundText(kMaxSmoothingWork) + ": lower --landmark-smoothing or --speed, or cut the clip");
  }
  if (s.verify) {
    const double per_step = std::ceil(1.0 / s.rate / s.sim.sim_timestep - 1e-9);
    const double sim_steps = per_step * static_cast<double>(steps);
    if (sim_steps > kMaxSimulationSteps)
      throw std::invalid_argument(made + "; replayed with --verify at --sim-timestep " + boundText(s.sim.sim_timestep) +
                                  " s that is " + boundText(sim_steps) + " simulation steps, over the ceiling of " +
                                  boundText(kMaxSimulationSteps) +
                                  ": raise --sim-timestep, raise --speed, or cut the clip");
  }
}

double clipDiskNeed(const SkeletonMotion& motion, const Robot& robot, const RunSettings& s) {
  const double steps = static_cast<double>(controlSteps(motion, s));
  const double nq = robot.model.nq, nv = robot.model.nv, nj = nv - 6;
  const double h5 = 8 * (2 * (nq + 3 * nv) + 140 + (s.link_poses ? 7.0 * robot.model.nb : 0.0));
  const double csv = 13 * (1 + 2 * nj + (s.csv_effort ? nj : 0) + (s.csv_base ? 13 : 0));
  const double trajectory = 8 * (nq + 2 * nv);
  const double frames = 8 * (4.0 * motion.jointCount() + 3.0 * motion.num_tracks) * motion.num_frames;
  return steps * (h5 + csv + trajectory) + frames + 2e6;  // the page (under 1 MB), the report and the rest
}

void checkFreeSpace(const std::string& folder, double need, const std::string& what) {
  if (const char* skip = std::getenv("MRAC_SKIP_DISK_CHECK"); skip && std::string(skip) == "1") return;
  struct statvfs v {};
  if (::statvfs(folder.c_str(), &v) != 0) return;
  const double free = static_cast<double>(v.f_bavail) * static_cast<double>(v.f_frsize);
  if (free >= need) return;
  auto size = [](double b) {
    char t[64];
    std::snprintf(t, sizeof t, b >= 1e9 ? "%.1f GB" : "%.0f MB", b >= 1e9 ? b / 1e9 : b / 1e6);
    return std::string(t);
  };
  throw formats::OutputError(folder + ": " + size(free) + " free, " + what + " needs about " + size(need) +
                             ": free some space or write the outputs elsewhere (-o)");
}

int batchJobs(int requested, bool over_cores, size_t clips, std::string* warning) {
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  int n = requested;
  if (n > cores && !over_cores) {
    if (warning)
      *warning = "--jobs " + std::to_string(requested) + " is more than the " + std::to_string(cores) +
                 " cores of this machine: using at most " + std::to_string(cores) + " (--jobs-over-cores to run " +
                 std::to_string(requested) + " at once anyway)";
    n = cores;
  }
  return std::max(1, std::min<int>(n, static_cast<int>(std::min<size_t>(clips, 1u << 20))));
}

}  // namespace mrac::tool
