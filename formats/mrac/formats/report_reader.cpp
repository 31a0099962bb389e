#include "mrac/formats/report_reader.hpp"

#include "mrac/formats/regular_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace mrac::formats {

using nlohmann::json;

namespace {

// The recorded JSON attributes (parameters, report) are read from files users pass around: any
// malformed text, type or value is refused naming the file, the attribute and the field, and never
// echoes the raw bytes (nlohmann's messages quote the invalid input).
[[noreturn]] void refuse(const std::string& path, const char* attr, const std::string& what) {
  throw std::runtime_error(path + ": attribute '" + std::string(attr) + "': " + what);
}

json parseObject(const std::string& path, const char* attr, const std::string& text) {
  if (text.empty()) return json::object();
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    refuse(path, attr, "not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception&) {
    refuse(path, attr, "not valid JSON");
  }
  if (!j.is_object()) refuse(path, attr, "not a JSON object");
  return j;
}

// A number field of a recorded object: `fallback` when absent, NaN when null (the writers write
// non-finite figures as null); any other type is refused.
double numberField(const std::string& path, const char* attr, const json& o, const std::string& where, const char* key,
                   double fallback) {
  if (!o.contains(key)) return fallback;
  const json& x = o[key];
  if (x.is_null()) return NAN;
  if (!x.is_number()) refuse(path, attr, where + key + " is not a number");
  return x.get<double>();
}

// A step count: an integer in [0, INT_MAX] (a double of 1e300 would overflow the conversion).
int countField(const std::string& path, const char* attr, const json& o, const std::string& where, const char* key) {
  if (!o.contains(key)) return 0;
  const json& x = o[key];
  const double d = x.is_number() ? x.get<double>() : -1;
  if (!(d >= 0 && d <= std::numeric_limits<int>::max() && d == std::floor(d)))
    refuse(path, attr, where + key + " is not a step count");
  return static_cast<int>(d);
}

std::string stringField(const std::string& path, const char* attr, const json& o, const std::string& where,
                        const char* key) {
  if (!o.contains(key) || o[key].is_null()) return std::string();
  if (!o[key].is_string()) refuse(path, attr, where + key + " is not a string");
  return o[key].get<std::string>();
}

// The recorded parameters report and verify use (here, recordedFilterOptions, the overlay): numbers
// in range and strings, when present.
void checkParameters(const std::string& path, const json& p) {
  for (const char* k : {"friction", "margin", "speed", "rate"}) {
    const double x = numberField(path, "parameters", p, "", k, 0.0);
    const bool zero_ok = std::string(k) == "margin";
    if (p.contains(k) && !(std::isfinite(x) && (x > 0 || (zero_ok && x == 0))))
      refuse(path, "parameters", std::string(k) + (std::isfinite(x) ? " is out of range" : " is not a number"));
  }
  for (const char* k : {"modification", "distribution", "robot", "urdf"})
    if (p.contains(k) && !p[k].is_string()) refuse(path, "parameters", std::string(k) + " is not a string");
}

// The IK figures are not in the per-step tables: carried over from the recorded report.
void carryOverIk(const std::string& path, const json& old, FeasibilityReport& rep) {
  if (!old.contains("ik")) return;
  const json& ik = old["ik"];
  if (!ik.is_object()) refuse(path, "report", "ik is not an object");
  rep.ik_available = true;
  const std::pair<const char*, double*> pairs[2] = {{"hand_error_median_m", rep.ik_hand_error_median},
                                                    {"hand_error_p95_m", rep.ik_hand_error_p95}};
  for (const auto& [key, out] : pairs) {
    out[0] = out[1] = NAN;  // absent: not recorded
    if (!ik.contains(key)) continue;
    const json& a = ik[key];
    if (!a.is_array() || a.size() != 2)
      refuse(path, "report", std::string("ik.") + key + " is not a pair [right, left]");
    for (int k = 0; k < 2; ++k) {
      if (a[k].is_number())
        out[k] = a[k].get<double>();
      else if (!a[k].is_null())
        refuse(path, "report", std::string("ik.") + key + "[" + std::to_string(k) + "] is not a number");
    }
  }
  rep.ik_min_capsule_distance = numberField(path, "report", ik, "ik.", "min_self_collision_distance_m", 0.0);
  rep.collision_margin = numberField(path, "report", ik, "ik.", "collision_margin_m", 0.0);
  rep.ik_not_converged = countField(path, "report", ik, "ik.", "not_converged_steps");
  rep.ik_torso_limited = countField(path, "report", ik, "ik.", "torso_limited_steps");
  rep.ik_legs_unreachable = countField(path, "report", ik, "ik.", "legs_unreachable_steps");
  if (ik.contains("min_self_collision_pair")) {  // the capsule pair the clearance reason names (absent before)
    const json& p = ik["min_self_collision_pair"];
    const std::string where = "ik.min_self_collision_pair.";
    if (!p.is_object()) refuse(path, "report", "ik.min_self_collision_pair is not an object");
    const json none = json::array();
    const json& links = p.contains("links") ? p["links"] : none;
    const json& index = p.contains("collision_capsules") ? p["collision_capsules"] : none;
    if (!links.is_array() || links.size() != 2 || !links[0].is_string() || !links[1].is_string())
      refuse(path, "report", where + "links is not a pair of link names");
    for (int k = 0; k < 2; ++k) {
      if (!index.is_array() || index.size() != 2)
        refuse(path, "report", where + "collision_capsules is not a pair of indices");
      const double x = index[k].is_number() ? index[k].get<double>() : -1;
      if (!(x >= 0 && x <= std::numeric_limits<int>::max() && x == std::floor(x)))
        refuse(path, "report", where + "collision_capsules[" + std::to_string(k) + "] is not an index");
      rep.ik_min_capsule_index[k] = static_cast<int>(x);
      rep.ik_min_capsule_links[k] = links[k].get<std::string>();
    }
    rep.ik_min_capsule_at = numberField(path, "report", p, where, "at_s", 0.0);
  }
}

// A list of [begin, end] pairs of seconds at `w` (the stance and flight phases).
std::vector<std::pair<double, double>> phaseList(const std::string& path, const json& a, const std::string& w) {
  if (!a.is_array()) refuse(path, "report", w + " is not an array");
  std::vector<std::pair<double, double>> out;
  for (size_t k = 0; k < a.size(); ++k) {
    const json& x = a[k];
    if (!x.is_array() || x.size() != 2 || !x[0].is_number() || !x[1].is_number())
      refuse(path, "report", w + "[" + std::to_string(k) + "] is not a [begin, end] pair of seconds");
    out.push_back({x[0].get<double>(), x[1].get<double>()});
  }
  return out;
}

// The actor's contact phases (tasks.actor_contacts): made from the mocap, not in the tables.
void readActorContacts(const std::string& path, const json& c, FeasibilityReport& rep) {
  const std::string where = "tasks.actor_contacts.";
  if (!c.is_object()) refuse(path, "report", "tasks.actor_contacts is not an object");
  rep.actor_contacts = stringField(path, "report", c, where, "summary");
  rep.actor_flight = numberField(path, "report", c, where, "flight_s", 0.0);
  if (c.contains("steps")) {
    const json& n = c["steps"];
    if (!n.is_array() || n.size() != 2) refuse(path, "report", where + "steps is not a pair of step counts");
    for (int s = 0; s < 2; ++s) {
      const char* key = s == 0 ? "[0]" : "[1]";
      rep.actor_steps[s] = countField(path, "report", json{{key, n[static_cast<size_t>(s)]}}, where + "steps", key);
    }
  }
  rep.actor_flight_phases.clear();
  if (c.contains("flight_phases_s"))  // absent before
    rep.actor_flight_phases = phaseList(path, c["flight_phases_s"], where + "flight_phases_s");
  if (!c.contains("stance_s")) return;
  const json& st = c["stance_s"];
  if (!st.is_object()) refuse(path, "report", where + "stance_s is not an object");
  const char* foot[2] = {"right", "left"};
  for (int s = 0; s < 2; ++s) {
    rep.actor_stance[s].clear();
    if (st.contains(foot[s])) rep.actor_stance[s] = phaseList(path, st[foot[s]], where + "stance_s." + foot[s]);
  }
}

// What the reference asks of each joint past a lost step is not in the tables either: the recorded
// limit_use.joints[].reference_torque (absent in files written before it was recorded), matched by name.
void mergeReferenceTorques(const std::string& path, const json& old, FeasibilityReport& rep) {
  if (!old.contains("limit_use")) return;
  const json& u = old["limit_use"];
  if (!u.is_object()) refuse(path, "report", "limit_use is not an object");
  if (!u.contains("joints")) return;
  const json& joints = u["joints"];
  if (!joints.is_array()) refuse(path, "report", "limit_use.joints is not an array");
  for (size_t k = 0; k < joints.size(); ++k) {
    const json& x = joints[k];
    const std::string where = "limit_use.joints[" + std::to_string(k) + "].";
    if (!x.is_object()) refuse(path, "report", where.substr(0, where.size() - 1) + " is not an object");
    const std::string name = stringField(path, "report", x, where, "name");
    const double t = numberField(path, "report", x, where, "reference_torque", 0.0);
    if (std::isnan(t)) continue;  // null: written as such when not finite
    if (!(t >= 0) || std::isinf(t)) refuse(path, "report", where + "reference_torque is not a non-negative number");
    for (JointUse& j : rep.joints)
      if (j.name == name) j.reference_torque = std::max(j.reference_torque, t);
  }
}

// An object section, absent (nullptr) when not recorded.
const json* sectionOf(const std::string& path, const char* attr, const json& old, const char* key) {
  if (!old.contains(key)) return nullptr;
  if (!old[key].is_object()) refuse(path, attr, std::string(key) + " is not an object");
  return &old[key];
}

// The run's input record: strings, and the parameters an object (written again as recorded).
ClipInput readInput(const std::string& path, const char* attr, const json& in) {
  ClipInput r;
  r.clip = stringField(path, attr, in, "input.", "clip");
  r.clip_sha256 = stringField(path, attr, in, "input.", "clip_sha256");
  r.parameters_sha256 = stringField(path, attr, in, "input.", "parameters_sha256");
  r.asf = stringField(path, attr, in, "input.", "asf");
  r.asf_sha256 = stringField(path, attr, in, "input.", "asf_sha256");
  if (in.contains("parameters")) {
    if (!in["parameters"].is_object()) refuse(path, attr, "input.parameters is not an object");
    r.parameters_json = in["parameters"].dump();  // parsed, hence valid UTF-8: no error handler needed
  }
  return r;
}

ClipTimings readTimings(const std::string& path, const json& t) {
  ClipTimings r;
  r.retarget = numberField(path, "report", t, "timing_s.", "retarget", NAN);
  r.ik = numberField(path, "report", t, "timing_s.", "ik", NAN);
  r.filter = numberField(path, "report", t, "timing_s.", "filter", NAN);
  if (t.contains("verify")) r.verify = numberField(path, "report", t, "timing_s.", "verify", NAN);
  return r;
}

// The sections the tables do not hold and the report does not assess: kept as recorded.
void readSections(const std::string& path, const json& old, ClipReport& report) {
  if (const json* in = sectionOf(path, "report", old, "input")) report.input = readInput(path, "report", *in);
  if (const json* t = sectionOf(path, "report", old, "timing_s")) report.timing = readTimings(path, *t);
  // The simulations' figures the .h5 does not store (the simulator's version, step checks, wall
  // times, the scope): the sections as recorded, written again verbatim.
  if (const json* v = sectionOf(path, "report", old, "verify")) report.verify_json = v->dump();
  if (const json* c = sectionOf(path, "report", old, "closed_loop")) report.closed_loop_json = c->dump();
}

}  // namespace

json recordedParameters(const std::string& path, const std::string& text) {
  json p = parseObject(path, "parameters", text);
  checkParameters(path, p);
  return p;
}

void mergeRecordedReport(const std::string& path, const std::string& text, ClipReport& report) {
  const json old = parseObject(path, "report", text);
  readSections(path, old, report);
  FeasibilityReport& rep = report.feasibility;
  carryOverIk(path, old, rep);
  if (old.contains("tasks")) {  // the task mode is not in the tables either
    const json& t = old["tasks"];
    if (!t.is_object()) refuse(path, "report", "tasks is not an object");
    rep.tasks = stringField(path, "report", t, "tasks.", "mode");
    rep.tasks_requested = stringField(path, "report", t, "tasks.", "requested");
    rep.tasks_reason = stringField(path, "report", t, "tasks.", "reason");
    rep.actor_foot_travel = numberField(path, "report", t, "tasks.", "actor_foot_travel_m", 0.0);
    rep.actor_turn = numberField(path, "report", t, "tasks.", "actor_turn_rad", 0.0);
    if (t.contains("actor_contacts")) readActorContacts(path, t["actor_contacts"], rep);  // absent before
  }
  if (old.contains("playback")) {  // the clip's timing: how it was played, not in the tables
    const json& p = old["playback"];
    if (!p.is_object()) refuse(path, "report", "playback is not an object");
    rep.speed = numberField(path, "report", p, "playback.", "speed", 1.0);
    if (!p.contains("froude_timing") || !p["froude_timing"].is_boolean())
      refuse(path, "report", "playback.froude_timing is not true or false");
    rep.froude_timing = p["froude_timing"].get<bool>();
    rep.leg_scale = numberField(path, "report", p, "playback.", "leg_scale", 1.0);
    rep.playback_speed = numberField(path, "report", p, "playback.", "playback_speed", rep.speed);
  }
  if (old.contains("stepping")) {  // --tasks stepping: the plan's and the IK's figures, not in the tables
    const json& p = old["stepping"];
    if (!p.is_object()) refuse(path, "report", "stepping is not an object");
    FeasibilityReport::Stepping& st = rep.stepping;
    st.used = true;
    auto pair = [&](const char* key, auto* out, bool count) {
      if (!p.contains(key)) return;
      const json& a = p[key];
      if (!a.is_array() || a.size() != 2 || !a[0].is_number() || !a[1].is_number() ||
          (count && (!a[0].is_number_integer() || !a[1].is_number_integer())))
        refuse(path, "report",
               std::string("stepping.") + key + " is not a [right, left] pair of " + (count ? "counts" : "numbers"));
      for (size_t k = 0; k < 2; ++k) out[k] = a[k].get<std::remove_pointer_t<decltype(out)>>();
    };
    pair("footholds", st.footholds, true);
    pair("unreachable_frames", st.unreachable_frames, true);
    pair("max_reach", st.max_reach, false);
    st.torso_lowered = countField(path, "report", p, "stepping.", "torso_lowered_steps");
    st.max_torso_lowering = numberField(path, "report", p, "stepping.", "max_torso_lowering_m", 0.0);
    st.legs_unreachable = countField(path, "report", p, "stepping.", "legs_unreachable_steps");
    st.max_stance_drift = numberField(path, "report", p, "stepping.", "max_stance_drift_m", 0.0);
    st.single_support_time = numberField(path, "report", p, "stepping.", "single_support_s", 0.0);
    st.double_support_time = numberField(path, "report", p, "stepping.", "double_support_s", 0.0);
  }
  if (old.contains("preview")) {  // the torso preview: how the output was filtered, not in the tables
    const json& p = old["preview"];
    if (!p.is_object()) refuse(path, "report", "preview is not an object");
    rep.preview_mode = stringField(path, "report", p, "preview.", "mode");
    if (!p.contains("used") || !p["used"].is_boolean()) refuse(path, "report", "preview.used is not true or false");
    rep.preview_used = p["used"].get<bool>();
    rep.preview_max_offset = numberField(path, "report", p, "preview.", "max_torso_offset_m", 0.0);
    rep.preview_max_correction = numberField(path, "report", p, "preview.", "max_zmp_correction_m", 0.0);
    rep.preview_com_height = numberField(path, "report", p, "preview.", "com_height_m", 0.0);
    rep.preview_rho = numberField(path, "report", p, "preview.", "com_per_torso", 0.0);
    if (p.contains("without_preview_lost")) {
      const json& l = p["without_preview_lost"];
      if (!l.is_object()) refuse(path, "report", "preview.without_preview_lost is not an object");
      rep.preview_lost_without_at = numberField(path, "report", l, "preview.without_preview_lost.", "at_s", 0.0);
      rep.preview_lost_without_reason = stringField(path, "report", l, "preview.without_preview_lost.", "reason");
    }
    rep.preview_unloaded_without = numberField(path, "report", p, "preview.", "without_preview_unloaded_s", 0.0);
  }
  if (old.contains("trajectory")) {  // where the clip lies in the output (issue 13)
    const json& t = old["trajectory"];
    if (!t.is_object()) refuse(path, "report", "trajectory is not an object");
    rep.clip_start = numberField(path, "report", t, "trajectory.", "clip_start_s", 0.0);
    rep.clip_duration = numberField(path, "report", t, "trajectory.", "clip_duration_s", 0.0);
    rep.usable_until = numberField(path, "report", t, "trajectory.", "usable_until_s", rep.usable_until);
    if (t.contains("stopped") && !t["stopped"].is_boolean())
      refuse(path, "report", "trajectory.stopped is not true or false");
  }
  // A filter that lost balance: the tables end at the lost step, so the reference statistics past that
  // step come from the recorded report (processMotion wrote them), and markLost states the verdict as
  // processMotion did: a regenerated report must not turn an infeasible clip feasible.
  if (old.contains("lost")) {
    const json& l = old["lost"];
    if (!l.is_object()) refuse(path, "report", "lost is not an object");
    if (l.contains("lost") && !l["lost"].is_boolean()) refuse(path, "report", "lost.lost is not true or false");
    // The reference's length, which the tables do not give past a lost step (nor the report's own
    // figure, processMotion's, before it: written for every clip).
    rep.reference_duration = numberField(path, "report", l, "lost.", "reference_duration_s", rep.reference_duration);
    if (l.value("lost", false)) {
      if (old.contains("reference")) {
        const json& r = old["reference"];
        if (!r.is_object()) refuse(path, "report", "reference is not an object");
        rep.reference_time_outside =
            numberField(path, "report", r, "reference.", "time_outside_s", rep.reference_time_outside);
        rep.reference_max_excursion =
            numberField(path, "report", r, "reference.", "max_excursion_m", rep.reference_max_excursion);
        rep.reference_time_outside_true = numberField(path, "report", r, "reference.", "time_outside_true_support_s",
                                                      rep.reference_time_outside_true);
      }
      mergeReferenceTorques(path, old, rep);
      const double at = numberField(path, "report", l, "lost.", "at_s", 0.0);
      const std::string why = stringField(path, "report", l, "lost.", "reason");
      const json t = old.contains("trajectory") ? old["trajectory"] : json::object();
      if (t.value("stopped", false) && rep.usable_until >= 0) {  // the output was brought to rest before the loss
        FeasibilityReport lost = rep;
        lost.lost_at = at;
        lost.lost_reason = why;
        markStopped(rep, lost, rep.usable_until);
      } else {
        markLost(rep, at, why);
      }
      if (old.contains("reasons") && old["reasons"].is_array())  // processMotion's task-mode hint
        for (const json& x : old["reasons"])
          if (x.is_string() && x.get<std::string>().rfind("converted as a whole-body", 0) == 0)
            rep.reasons.push_back(x.get<std::string>());
    }
  }
  if (rep.preview_used && !rep.lost) markPreviewed(rep);  // as filterTrajectory says it (markStopped: stopped)
}

namespace {
constexpr std::size_t kMaxReportBytes = std::size_t(64) << 20;  // per-joint and per-phase figures, none per step
}  // namespace

std::optional<ClipInput> recordedInput(const std::string& report_path) {
  std::string text, error;  // a regular file, bounded: a FIFO or device named NAME.report.json must not block
  if (!readRegularFile(report_path, kMaxReportBytes, text, error)) return std::nullopt;
  try {
    const json old = parseObject(report_path, "input", text);
    const json* in = sectionOf(report_path, "input", old, "input");
    if (!in) return std::nullopt;
    return readInput(report_path, "input", *in);
  } catch (const std::runtime_error&) {  // malformed: the clip is done again
    return std::nullopt;
  }
}

namespace {
const json* member(const json& j, std::initializer_list<const char*> keys) {
  const json* p = &j;
  for (const char* k : keys) {
    if (!p->is_object() || !p->contains(k)) return nullptr;
    p = &(*p)[k];
  }
  return p;
}
double numberAt(const json& j, std::initializer_list<const char*> keys) {
  const json* p = member(j, keys);
  return p && p->is_number() ? p->get<double>() : NAN;
}
std::string textAt(const json& j, std::initializer_list<const char*> keys) {
  const json* p = member(j, keys);
  return p && p->is_string() ? p->get<std::string>() : std::string();
}
}  // namespace

ReportDigest reportDigest(const std::string& path, const std::string& text) {
  const json j = parseObject(path, "report", text);
  ReportDigest r;
  r.verdict = textAt(j, {"verdict"});
  if (const json* reasons = member(j, {"reasons"}); reasons && reasons->is_array())
    for (const json& x : *reasons)
      if (x.is_string()) r.reasons.push_back(x.get<std::string>());
  r.simulated = textAt(j, {"verify", "filtered", "verdict"});
  r.tasks = textAt(j, {"tasks", "mode"});
  r.robot = textAt(j, {"robot"});
  const double steps = numberAt(j, {"steps"});
  r.steps = steps >= 0 && steps <= std::numeric_limits<int>::max() ? static_cast<int>(steps) : 0;
  const double output = numberAt(j, {"duration_s"}), clip = numberAt(j, {"trajectory", "clip_duration_s"});
  const double start = numberAt(j, {"trajectory", "clip_start_s"}), until = numberAt(j, {"usable_until_s"});
  const bool recorded = std::isfinite(clip) && clip > 0 && std::isfinite(start) && std::isfinite(until);
  r.duration = recorded ? clip : output;
  r.usable = recorded ? std::clamp(until - start, 0.0, clip) : output;
  r.reference_time_outside = numberAt(j, {"reference", "time_outside_s"});
  r.max_torso_shift = numberAt(j, {"filtered", "max_torso_shift_m"});
  r.peak_torque = numberAt(j, {"limit_use", "peak_torque"});
  return r;
}

ReportDigest readReportDigest(const std::string& path) {
  std::string text, error;
  if (!readRegularFile(path, kMaxReportBytes, text, error))
    throw std::runtime_error(path + ": cannot read the report: " + error);
  return reportDigest(path, text);
}

}  // namespace mrac::formats
