#include "mrac/formats/report_writer.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::formats {

using nlohmann::json;

namespace {
json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json time(double t) { return t < 0 ? json(nullptr) : json(num(t)); }
json agreement(const verify::CopAgreement& a) {
  return {{"samples", a.samples}, {"median", num(a.median)}, {"p95", num(a.p95)}, {"max", num(a.max)}};
}

// One simulation's verdict and figures (the same for the PD replays and the closed loop).
json replayJson(const verify::ReplayResult& r, const verify::CopAgreement& a) {
  json j;
  j["verdict"] = verify::replayVerdictName(r.verdict);
  j["reasons"] = r.reasons;
  j["steps_simulated"] = r.steps;
  j["steps"] = r.trajectory_steps;
  j["falls_at_s"] = time(r.fall_time);
  j["tips_at_s"] = time(r.tip_time);
  j["slides_at_s"] = time(r.slide_time);
  j["max_slip_m"] = {num(r.max_slip[0]), num(r.max_slip[1])};
  j["not_flat_time_s"] = {num(r.not_flat_time[0]), num(r.not_flat_time[1])};
  j["max_corner_lift_m"] = {num(r.max_lift[0]), num(r.max_lift[1])};
  j["max_pelvis_error_rad"] = num(r.max_base_error);
  j["max_tracking_error"] = num(r.max_tracking_error);
  j["rms_tracking_error"] = num(r.rms_tracking_error);
  j["max_torque_use"] = num(r.max_torque_use);
  j["torque_saturated_s"] = num(r.saturated_time);
  j["normal_force_n"] = {num(r.min_total_normal_force), num(r.max_total_normal_force)};
  j["cop_vs_zmp_m"] = agreement(a);
  j["wall_s"] = num(r.wall_seconds);
  if (!r.step_check.empty()) {  // verify/step_check.hpp: every step tried, coarsest first
    json trials = json::array();
    for (const auto& t : r.step_check)
      trials.push_back({{"timestep_s", t.timestep}, {"verdict", verify::replayVerdictName(t.verdict)}});
    j["step_check"] = {{"trials", trials}, {"converged", r.step_converged}, {"timestep_s", r.options.timestep}};
  }
  return j;
}

json phasesJson(const std::vector<std::pair<double, double>>& phases) {
  json a = json::array();
  for (const auto& [begin, end] : phases) a.push_back({num(begin), num(end)});
  return a;
}

json simulationOptions(const verify::ReplayOptions& o) {
  return {{"timestep_s", o.timestep},
          {"settle_s", o.settle},
          {"pd_bandwidth_hz", o.pd_bandwidth},
          {"pd_leg_bandwidth_hz", o.pd_leg_bandwidth},
          {"pd_damping_ratio", o.pd_damping_ratio},
          {"clamp_torques", o.clamp_torques},
          {"friction", o.friction},
          {"contact_timeconst_s", o.contact_timeconst},
          {"lift_tolerance_m", o.lift_tolerance},
          {"tip_time_s", o.tip_time},
          {"slip_limit_m", o.slip_limit},
          {"fall_height_m", o.fall_height},
          {"fall_tilt_rad", o.fall_tilt}};
}
}  // namespace

std::string verificationJson(const verify::Verification& v, const std::string& scope) {
  json j;
  j["scope"] = scope;
  j["simulator"] = "MuJoCo " + v.simulator;
  j["filtered"] = replayJson(v.filtered, v.filtered_agreement);
  if (v.has_reference) j["reference"] = replayJson(v.reference, v.reference_agreement);
  j["options"] = simulationOptions(v.filtered.options);
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";  // as the report: a URDF name need not be UTF-8
}

std::string closedLoopJson(const verify::ClosedLoopResult& c) {
  json j = replayJson(c.replay, c.output_agreement);
  j.erase("cop_vs_zmp_m");
  j["simulator"] = "MuJoCo " + c.simulator;
  j["cop_vs_output_zmp_m"] = agreement(c.output_agreement);
  j["cop_vs_reference_zmp_m"] = agreement(c.reference_agreement);
  j["filter"] = {{"control_rate_hz", num(c.control_rate)},
                 {"substeps", c.substeps},
                 {"support_margin_m", num(c.support_margin)},
                 {"modification", verify::modificationName(c.modification)},
                 {"distribution", verify::distributionName(c.distribution)},
                 {"lost", c.filter_lost},
                 {"lost_at_s", time(c.lost_time)},
                 {"lost_reason", c.lost_reason},
                 {"modified_time_s", num(c.modified_time)},
                 {"max_torso_error_m", num(c.max_torso_error)}};
  if (!c.note.empty()) j["note"] = c.note;
  json o = simulationOptions(c.replay.options);
  for (const char* k : {"pd_bandwidth_hz", "pd_leg_bandwidth_hz", "pd_damping_ratio"}) o.erase(k);  // no PD in the loop
  j["options"] = o;
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";  // as the report: a URDF name need not be UTF-8
}

namespace {
json feasibilityJson(const FeasibilityReport& r, const std::string& clip, const std::string& robot) {
  json j;
  j["mrac_version"] = MRAC_VERSION;
  j["clip"] = clip;
  j["robot"] = robot;
  j["verdict"] = verdictName(r.verdict);
  j["reasons"] = r.reasons;
  j["steps"] = r.steps;
  j["duration_s"] = num(r.duration);
  j["rate_hz"] = num(r.rate);
  j["support_margin_m"] = num(r.support_margin);
  j["reference"] = {{"time_outside_s", num(r.reference_time_outside)},
                    {"time_outside_true_support_s", num(r.reference_time_outside_true)},
                    {"max_excursion_m", num(r.reference_max_excursion)}};
  j["filtered"] = {{"min_zmp_margin_m", num(r.output_min_margin)},
                   {"time_outside_s", num(r.output_time_outside)},
                   {"modified_time_s", num(r.modified_time)},
                   {"max_torso_shift_m", num(r.max_torso_shift)},
                   {"max_torso_rotation_deg", num(r.max_torso_rotation * 180.0 / M_PI)},
                   {"longest_synchronisation_s", num(r.longest_synchronisation)},
                   {"flight_time_s", num(r.flight_time)},
                   {"foot_unloaded_s", num(r.foot_unloaded_time)},
                   {"max_torso_residual", num(r.max_f_t)},
                   {"max_residual_paper_m", num(r.max_residual_paper)},
                   {"max_residual_exact_m", num(r.max_residual_exact)}};
  json joints = json::array();
  for (const auto& u : r.joints)
    joints.push_back({{"name", u.name},
                      {"position", num(u.position)},
                      {"velocity", num(u.velocity)},
                      {"torque", num(u.torque)},
                      {"reference_torque", num(u.reference_torque)}});
  j["limit_use"] = {{"peak_position", num(r.peak.position)},
                    {"peak_velocity", num(r.peak.velocity)},
                    {"peak_torque", num(r.peak.torque)},
                    {"peak_torque_joint", r.peak.name},
                    {"joints", joints}};
  j["feet"] = {{"right", {{"friction_use", num(r.friction_use[0])}, {"max_yaw_moment_nm", num(r.max_yaw_moment[0])}}},
               {"left", {{"friction_use", num(r.friction_use[1])}, {"max_yaw_moment_nm", num(r.max_yaw_moment[1])}}}};
  json dist;
  for (int k = 0; k < 6; ++k)
    dist[distributionStatusName(static_cast<DistributionStatus>(k))] = r.distribution_counts[k];
  j["distribution_steps"] = dist;
  j["finite"] = r.finite;
  j["lost"] = {{"lost", r.lost},
               {"at_s", num(r.lost_at)},
               {"reason", r.lost_reason},
               {"reference_duration_s", num(r.reference_duration)}};
  if (!r.preview_mode.empty()) {
    j["preview"] = {{"mode", r.preview_mode},
                    {"used", r.preview_used},
                    {"max_torso_offset_m", num(r.preview_max_offset)},
                    {"max_zmp_correction_m", num(r.preview_max_correction)},
                    {"com_height_m", num(r.preview_com_height)},
                    {"com_per_torso", num(r.preview_rho)}};
    if (r.preview_lost_without_at >= 0)
      j["preview"]["without_preview_lost"] = {{"at_s", num(r.preview_lost_without_at)},
                                              {"reason", r.preview_lost_without_reason}};
    if (r.preview_unloaded_without > 0) j["preview"]["without_preview_unloaded_s"] = num(r.preview_unloaded_without);
  }
  j["usable_until_s"] = num(r.usable_until);
  j["trajectory"] = {{"usable_until_s", num(r.usable_until)},   {"clip_start_s", num(r.clip_start)},
                     {"clip_duration_s", num(r.clip_duration)}, {"stopped", r.stopped},
                     {"start_speed", num(r.start_speed)},       {"end_speed", num(r.end_speed)},
                     {"ends_at_rest", r.end_speed < 1e-3}};
  if (r.ik_available)
    j["ik"] = {{"hand_error_median_m", {num(r.ik_hand_error_median[0]), num(r.ik_hand_error_median[1])}},
               {"hand_error_p95_m", {num(r.ik_hand_error_p95[0]), num(r.ik_hand_error_p95[1])}},
               {"min_self_collision_distance_m", num(r.ik_min_capsule_distance)},
               {"collision_margin_m", num(r.collision_margin)},
               {"not_converged_steps", r.ik_not_converged},
               {"torso_limited_steps", r.ik_torso_limited},
               {"legs_unreachable_steps", r.ik_legs_unreachable}};
  if (r.ik_available && r.ik_min_capsule_index[0] >= 0 &&
      r.ik_min_capsule_index[1] >= 0)  // where the clearance was smallest
    j["ik"]["min_self_collision_pair"] = {
        {"links", {r.ik_min_capsule_links[0], r.ik_min_capsule_links[1]}},
        {"collision_capsules", {r.ik_min_capsule_index[0], r.ik_min_capsule_index[1]}},
        {"at_s", num(r.ik_min_capsule_at)}};
  if (!r.tasks.empty())
    j["tasks"] = {
        {"mode", r.tasks},
        {"requested", r.tasks_requested},
        {"reason", r.tasks_reason},
        {"actor_foot_travel_m", num(r.actor_foot_travel)},
        {"actor_turn_rad", num(r.actor_turn)},
        {"actor_contacts",
         {{"summary", r.actor_contacts},
          {"steps", {r.actor_steps[0], r.actor_steps[1]}},
          {"flight_s", num(r.actor_flight)},
          {"flight_phases_s", phasesJson(r.actor_flight_phases)},
          {"stance_s", {{"right", phasesJson(r.actor_stance[0])}, {"left", phasesJson(r.actor_stance[1])}}}}}};
  if (r.stepping.used) {  // --tasks stepping (docs/stepping.md)
    const FeasibilityReport::Stepping& st = r.stepping;
    j["stepping"] = {{"footholds", {st.footholds[0], st.footholds[1]}},
                     {"unreachable_frames", {st.unreachable_frames[0], st.unreachable_frames[1]}},
                     {"max_reach", {num(st.max_reach[0]), num(st.max_reach[1])}},
                     {"torso_lowered_steps", st.torso_lowered},
                     {"max_torso_lowering_m", num(st.max_torso_lowering)},
                     {"legs_unreachable_steps", st.legs_unreachable},
                     {"max_stance_drift_m", num(st.max_stance_drift)},
                     {"single_support_s", num(st.single_support_time)},
                     {"double_support_s", num(st.double_support_time)}};
  }
  if (!r.tasks.empty())  // run from a clip (processMotion)
    j["playback"] = {{"speed", num(r.speed)},
                     {"froude_timing", r.froude_timing},
                     {"leg_scale", num(r.leg_scale)},
                     {"playback_speed", num(r.playback_speed)}};
  return j;
}

json inputJson(const ClipInput& in) {
  json j = {{"clip", in.clip}, {"clip_sha256", in.clip_sha256}, {"parameters_sha256", in.parameters_sha256}};
  if (!in.parameters_json.empty()) j["parameters"] = json::parse(in.parameters_json);
  if (!in.asf.empty()) j["asf"] = in.asf;
  if (!in.asf_sha256.empty()) j["asf_sha256"] = in.asf_sha256;
  return j;
}

// The timings as measured: not num(), though a non-finite one dumps as null all the same.
json timingJson(const ClipTimings& t) {
  json j = {{"retarget", t.retarget}, {"ik", t.ik}, {"filter", t.filter}};
  if (t.verify) j["verify"] = *t.verify;
  return j;
}

std::string dumpReport(const json& j) { return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n"; }
}  // namespace

std::string reportJson(const FeasibilityReport& r, const std::string& clip, const std::string& robot) {
  return dumpReport(feasibilityJson(r, clip, robot));
}

// The sections as one document: json's object keeps its keys sorted, so the text does not depend on
// the order they are set in here.
std::string reportJson(const ClipReport& r) {
  json j = feasibilityJson(r.feasibility, r.clip, r.robot);
  if (r.input) j["input"] = inputJson(*r.input);
  if (r.timing) j["timing_s"] = timingJson(*r.timing);
  if (!r.verify_json.empty()) j["verify"] = json::parse(r.verify_json);
  if (!r.closed_loop_json.empty()) j["closed_loop"] = json::parse(r.closed_loop_json);
  return dumpReport(j);
}

namespace {
// The trajectory JSON's numbers exactly as nlohmann::json's dump writes them (its own shortest
// round-trip formatter, ".0" on integral values, null for NaN and infinities), without the document.
void putNumber(std::ostream& o, double x) {
  if (!std::isfinite(x)) {
    o.write("null", 4);
    return;
  }
  char b[64];
  const char* end = nlohmann::detail::to_chars(b, b + sizeof b, x);
  o.write(b, end - b);
}
// A table as json's dump(-1) of table(): rows of numbers, a 1-column table as a flat array.
void putTable(std::ostream& o, const Table& t) {
  o.put('[');
  for (int i = 0; i < t.rows(); ++i) {
    if (i) o.put(',');
    if (t.cols == 1) {
      putNumber(o, t(i, 0));
      continue;
    }
    o.put('[');
    for (int c = 0; c < t.cols; ++c) {
      if (c) o.put(',');
      putNumber(o, t(i, c));
    }
    o.put(']');
  }
  o.put(']');
}
}  // namespace

// The keys in json's order (std::map: sorted), so the text is the one the document would dump.
void writeTrajectoryJson(std::ostream& o, const Model& m, const ClipResult& r) {
  const auto key = [&](const char* k, const Table& t) {
    o << k;
    putTable(o, t);
  };
  const auto strings = [&](const std::vector<std::string>& v) {
    o << json(v).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  key("{\"a\":", r.a);
  key(",\"feet\":{\"left\":{\"force\":", r.foot_force[1]);
  key(",\"zmp\":", r.foot_zmp[1]);
  key("},\"right\":{\"force\":", r.foot_force[0]);
  key(",\"zmp\":", r.foot_zmp[0]);
  key("}},\"mode\":", r.mode);
  key(",\"q\":", r.q);
  o << ",\"q_columns\":";
  strings(positionColumns(m));
  o << ",\"rate\":" << json(r.rate).dump();
  key(",\"tau\":", r.tau);
  key(",\"time\":", r.time);
  key(",\"v\":", r.v);
  o << ",\"v_columns\":";
  strings(velocityColumns(m));
  key(",\"zmp\":{\"output\":", r.zmp_output);
  key(",\"reference\":", r.zmp_reference);
  o << "}}\n";
}
std::string trajectoryJson(const Model& m, const ClipResult& r) {
  std::ostringstream o;
  writeTrajectoryJson(o, m, r);
  return o.str();
}

void writeTrajectoryJsonFile(const std::string& path, const Model& m, const ClipResult& r) {
  AtomicTextFile f(path);
  writeTrajectoryJson(f.stream(), m, r);
  f.commit();
}

}  // namespace mrac::formats
