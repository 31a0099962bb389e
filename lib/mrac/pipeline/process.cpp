#include "mrac/pipeline/process.hpp"

#include "mrac/ik/ik_settings.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "mrac/pipeline/stepping.hpp"

namespace mrac {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

const char* previewModeName(PreviewMode m) {
  switch (m) {
    case PreviewMode::Off: return "off";
    case PreviewMode::Auto: return "auto";
    case PreviewMode::On: return "on";
  }
  return "?";
}

PreviewMode parsePreviewMode(const std::string& name) {
  for (PreviewMode m : {PreviewMode::Off, PreviewMode::Auto, PreviewMode::On})
    if (name == previewModeName(m)) return m;
  throw std::invalid_argument("preview mode '" + name + "': expected off, auto or on");
}

namespace {
// One run of the filter over ref (with the torso preview when given): out.result, out.report (the
// reference statistics past a lost step included). zmp, supported: the reference ZMP of every step
// (for planning a preview). record_reference false: the reference's q, v, a are not copied into the
// record (the caller moves them in).
void runFilter(const Robot& robot, const ik::JointTrajectory& ref, const PipelineOptions& o,
               const TorsoPreview* preview, ClipOutput& out, bool record_reference, std::vector<Vec2>* zmp,
               std::vector<char>* supported) {
  const auto t0 = std::chrono::steady_clock::now();
  FilterOptions fo = o.filter;
  fo.dt = 1.0 / ref.rate;
  fo.reference_torques = true;  // recorded for the reference replay (mrac verify)
  MracFilter filter(robot, fo);
  ik::TrajectoryRows rows(ref);
  {
    const ik::TrajectoryRows::Row r0 = rows.at(0);
    filter.reset(r0.q, r0.v);
  }
  std::optional<ClipRecorder> rec;
  if (o.record_sink)  // streamed (issue 18): the rows to the sink a chunk at a time, the report as they go
    rec.emplace(robot, ref.rate, ref.size(), record_reference, o.record_sink(), fo.support_margin, o.feasibility);
  else
    rec.emplace(robot, ref.rate, ref.size(), record_reference);
  int lost_at = -1;
  std::string lost_reason;
  if (zmp) zmp->assign(ref.size(), Vec2::Zero()), supported->assign(ref.size(), 0);
  auto keep = [&](int k, const FilterStep& st) {
    if (!zmp) return;
    (*zmp)[k] = st.zmp_reference.p.head<2>();
    (*supported)[k] = st.zmp_reference.supported;
  };
  for (int k = 0; k < ref.size(); ++k) {
    if (preview) filter.setTorsoPreview(preview->p[k], preview->v[k], preview->a[k]);
    const ik::TrajectoryRows::Row row = rows.at(k);
    const FilterStep& st = filter.step(row.q, row.v, row.a);
    if (st.lost) {  // the output ends here: nothing past this step is balanced
      lost_at = k;
      lost_reason = st.lost_reason;
      break;
    }
    keep(k, st);
    rec->record(k / ref.rate, st, row.q, row.v, row.a);
    if (o.progress) o.progress("filter", k + 1, ref.size());
  }
  if (o.progress) o.progress("filter", ref.size(), ref.size());
  if (rec->streamed()) out.report = rec->finish();
  out.result = std::move(rec->result());
  out.result.lead_in = ref.lead_in;
  out.seconds_filter += since(t0);
  if (!out.result.sink) out.report = assessFeasibility(robot, out.result, fo.support_margin, o.feasibility);
  FeasibilityReport& rep = out.report;
  rep.reference_duration = ref.size() / ref.rate;
  if (lost_at >= 0) {
    // The reference past the lost step still counts for the reference statistics, against both supports,
    // and for what it asks of the joints (the lost filter goes on computing the reference's ZMP and torques).
    for (int k = lost_at; k < ref.size(); ++k) {
      const ik::TrajectoryRows::Row row = rows.at(k);
      const FilterStep& st = filter.step(row.q, row.v, row.a);  // lost_at again: the same reference
      keep(k, st);
      const ZmpResult& z = st.zmp_reference;
      const Vec2 p = z.p.head<2>();
      addReferenceStep(rep, z.supported, st.reference_distance,
                       z.supported ? filter.support().signedDistance(p) : INFINITY, fo.dt);
      addReferenceTorques(rep, robot.model, st.tau_reference);
    }
    markLost(rep, lost_at / ref.rate, lost_reason);
  }
  if (preview) recordPreview(rep, *preview);
}

}  // namespace

void recordPreview(FeasibilityReport& rep, const TorsoPreview& preview) {
  rep.preview_used = true;
  rep.preview_max_offset = preview.max_offset;
  rep.preview_max_correction = preview.max_correction;
  rep.preview_com_height = preview.com_height;
  rep.preview_rho = preview.rho;
}

void keepPreviewedRun(ClipOutput& out, ClipOutput& previewed) {
  const FeasibilityReport first = std::move(out.report);
  out.result = std::move(previewed.result);
  out.report = std::move(previewed.report);
  if (first.lost) {
    out.report.preview_lost_without_at = first.lost_at;
    out.report.preview_lost_without_reason = first.lost_reason;
  } else {
    out.report.preview_unloaded_without = first.foot_unloaded_time;
  }
  if (!out.report.lost) markPreviewed(out.report);
}

namespace {
// filterTrajectory: the filter over ref, and with the torso preview as o.preview asks (auto: planned
// from the first run's reference ZMP when that run lost balance or left a foot unloaded, kept when the
// second run balances, and unloads a foot for less time when the first balanced).
void filterReference(const Robot& robot, const ik::JointTrajectory& ref, const PipelineOptions& o, ClipOutput& out,
                     ik::JointTrajectory* adopt) {
  if (ref.size() == 0) throw std::invalid_argument("the reference trajectory is empty");
  const bool plan = o.preview != PreviewMode::Off;
  if (adopt && adopt->spill) adopt = nullptr;  // spilled: nothing to move, the record keeps its reference q
  std::vector<Vec2> zmp;
  std::vector<char> supported;
  runFilter(robot, ref, o, nullptr, out, adopt == nullptr, plan ? &zmp : nullptr, &supported);
  out.report.preview_mode = previewModeName(o.preview);
  if (plan && (o.preview == PreviewMode::On || out.report.lost || out.report.foot_unloaded_time > 0)) {
    FilterOptions fo = o.filter;
    fo.dt = 1.0 / ref.rate;
    MracFilter probe(robot, fo);  // the support and the ground the filter has at the first reference state
    ik::TrajectoryRows rows(ref);
    const ik::TrajectoryRows::Row r0 = rows.at(0);
    probe.reset(r0.q, r0.v);
    const TorsoPreview preview =
        planTorsoPreview(robot, zmp, supported, probe.supportShrunk(), probe.groundHeight(), fo.dt, o.preview_options);
    std::vector<Vec2>().swap(zmp);
    // The first run's record goes before the second is made (two records of a long clip at once
    // otherwise, issue 18); in the rare case it is kept after all (auto, and the preview loses too),
    // it is made again: the filter is deterministic, the same bits (Pipeline.PreviewRerunKeepsTheFirstRun).
    out.result = ClipResult();
    ClipOutput second;
    runFilter(robot, ref, o, &preview, second, adopt == nullptr, nullptr, nullptr);
    out.seconds_filter += second.seconds_filter;
    if (o.preview == PreviewMode::On ||
        (!second.report.lost &&
         (out.report.lost || second.report.foot_unloaded_time < out.report.foot_unloaded_time))) {
      out.report.preview_mode = second.report.preview_mode = previewModeName(o.preview);
      keepPreviewedRun(out, second);
    } else {
      second = ClipOutput();
      runFilter(robot, ref, o, nullptr, out, adopt == nullptr, nullptr, nullptr);
      out.report.preview_mode = previewModeName(o.preview);
    }
  }
  ClipResult& r = out.result;
  if (adopt && (r.sink || r.reference_tau.rows() == r.steps())) {  // what the recorder copies otherwise
    r.reference_q = std::move(adopt->q);
    r.reference_v = std::move(adopt->v);
    r.reference_a = std::move(adopt->a);
    for (Table* t : {&r.reference_q, &r.reference_v, &r.reference_a})
      if (r.sink && !r.sink->keeps(r, *t))  // streamed: in the sink's file already
        t->release();
      else
        t->resizeRows(r.steps());
  }
}
}  // namespace

void filterTrajectory(const Robot& robot, const ik::JointTrajectory& ref, const PipelineOptions& o, ClipOutput& out) {
  filterReference(robot, ref, o, out, nullptr);
}

ik::IkOptions ikOptionsFor(const PipelineOptions& o, TaskMode tasks) {
  ik::IkOptions ik = o.ik;
  if (tasks == TaskMode::UpperBody) {  // the torso's place is the IK's
    ik.com_gain = o.upper_body.com_gain;
    ik.torso_max_acceleration = o.upper_body.torso_max_acceleration;
    ik.torso_max_angular_acceleration = o.upper_body.torso_max_angular_acceleration;
  }
  return ik;
}

ik::IkOptions ikOptionsFor(const Robot& robot, const PipelineOptions& o, TaskMode tasks) {
  ik::IkOptions ik = ikOptionsFor(o, tasks);
  ik::applyIkSettings(robot.config.ik_settings, ik);
  return ik;
}

namespace {
// What processMotion keeps of the IK's per-sample record once ik_summary has it: nothing (0.2 kB per step).
void releaseIkStatus(ik::JointTrajectory& t) {
  std::vector<ik::IkFrameStatus>().swap(t.status);
  std::vector<Pose>().swap(t.torso_target);
}

// A lost clip: its landmarks cut `back` seconds before the loss, through the IK again (lead-out, return
// to standing, hold) and the filter. The first cut whose output keeps its balance replaces the output;
// the report stays the clip's (markStopped). The IK and the filter are causal, so up to the cut
// (less the landmark smoothing's reach, 3σ) the new output is the old one.
// The landmarks are made again from the motion as the IK asks for them (retarget on demand: neither
// processMotion nor the cuts hold a clip's landmarks; the retargeting is deterministic and a small
// part of the time), each cut the first frames of the clip's.
void stopBeforeLoss(const Robot& robot, const SkeletonMotion& motion, const PipelineOptions& o, ClipOutput& out) {
  const FeasibilityReport lost = out.report;
  const double lead = out.trajectory.lead_in;
  const auto t_retarget = std::chrono::steady_clock::now();
  LandmarkMotion cut = retarget(motion, robot, o.retarget, true);  // made as the IK asks for them
  cut.rate *= playbackSpeed(o, cut.leg_scale);
  out.seconds_retarget += since(t_retarget);
  for (double back : {0.5, 1.0, 2.0, 4.0, 8.0}) {
    const double until = std::max(lead, lost.lost_at - back);
    const size_t frames = static_cast<size_t>(std::floor((until - lead) * cut.rate + 1e-9)) + 1;
    cut.keepFirst(static_cast<int>(std::min<size_t>(cut.frameCount(), std::max<size_t>(frames, 2))));
    ClipOutput stop;
    const auto t0 = std::chrono::steady_clock::now();
    ik::IkSummary cut_summary;  // the clip's summary stays the whole clip's: the status not kept
    stop.trajectory = ik::solveIk(robot, cut, ikOptionsFor(robot, o, cut.tasks), {}, &cut_summary,
                                  o.trajectory_spill ? o.trajectory_spill() : nullptr);
    out.seconds_ik += since(t0);
    filterReference(robot, stop.trajectory, o, stop, &stop.trajectory);
    out.seconds_filter += stop.seconds_filter;
    if (!stop.report.lost) {
      markStopped(stop.report, lost, lead + (cut.frameCount() - 1) / cut.rate);
      out.trajectory = std::move(stop.trajectory);
      out.result = std::move(stop.result);
      out.report = std::move(stop.report);
      return;
    }
    if (until <= lead) return;
  }
}
}  // namespace

double playbackSpeed(const PipelineOptions& o, double leg_scale) {
  if (!o.froude_timing) return o.speed;
  if (!(leg_scale > 0) || !std::isfinite(leg_scale))
    throw std::invalid_argument("Froude timing: the leg scale " + std::to_string(leg_scale) + " is not positive");
  return o.speed / std::sqrt(leg_scale);
}

ClipOutput processMotion(const Robot& robot, const SkeletonMotion& motion, const PipelineOptions& o) {
  if (!(o.speed > 0)) throw std::invalid_argument("speed must be positive");
  ClipOutput out;
  auto t0 = std::chrono::steady_clock::now();
  // The landmarks made as the IK asks for them (the clip's are not held: 1.4 kB a frame), except for
  // the stepping mode (its planning reads them whole).
  out.landmarks = retarget(motion, robot, o.retarget, true);
  const double playback = playbackSpeed(o, out.landmarks.leg_scale);
  out.landmarks.rate *= playback;  // the same frames, played faster or slower
  out.seconds_retarget = since(t0);
  t0 = std::chrono::steady_clock::now();
  ik::StepProgress ik_progress;
  if (o.progress) ik_progress = [&o](int done, int total) { o.progress("IK", done, total); };
  const bool stepping = out.landmarks.tasks == TaskMode::Stepping;  // pipeline/stepping.hpp
  ik::SteppingSchedule schedule;
  FeasibilityReport::Stepping stepping_figures;
  const ik::IkOptions ik_options = ikOptionsFor(robot, o, out.landmarks.tasks);
  if (stepping) {
    schedule = steppingIk(robot, out, ik_options, ik_progress, stepping_figures);
    out.ik_summary = ik::summarize(robot, out.trajectory);
    releaseIkStatus(out.trajectory);
  } else {  // the landmarks made and low-passed as the IK asks for them (the clip's not held), the
            // status summarised as it goes (not kept)
    out.trajectory = ik::solveIkInPlace(robot, out.landmarks, ik_options, ik_progress, &out.ik_summary,
                                        o.trajectory_spill ? o.trajectory_spill() : nullptr);
  }
  out.seconds_ik = since(t0);
  const size_t clip_frames = static_cast<size_t>(out.landmarks.frameCount());
  out.actor = decimateLandmarks(out.landmarks, out.trajectory.lead_in);  // bounded: for the report's viewer
  out.landmarks.releaseFrames();  // the IK is done with them
  if (stepping)
    filterStepping(robot, out.trajectory, schedule, o, stepping_figures, out, &out.trajectory);
  else
    filterReference(robot, out.trajectory, o, out, &out.trajectory);
  if (out.report.lost && o.stop_before_loss && !stepping) stopBeforeLoss(robot, motion, o, out);
  FeasibilityReport& rep = out.report;
  rep.clip_start = out.trajectory.lead_in;
  rep.clip_duration = clip_frames == 0 ? 0.0 : (clip_frames - 1) / out.landmarks.rate;
  if (!rep.lost) rep.usable_until = rep.clip_start + rep.clip_duration;  // then the return to standing
  out.result.clip_end = clipEnd(rep);
  rep.ik_available = true;
  rep.tasks = taskModeName(out.landmarks.tasks);
  rep.tasks_requested = taskModeName(out.landmarks.tasks_requested);
  rep.tasks_reason = out.landmarks.tasks_reason;
  rep.actor_foot_travel = out.landmarks.actor_foot_travel;
  rep.actor_turn = out.landmarks.actor_turn;
  // The actor's contact phases in seconds of the clip as replayed (at --speed), as clip_duration.
  ContactSchedule contacts = out.landmarks.actor_contacts;
  contacts.rate *= playback;
  rep.actor_contacts = contactSummary(contacts);
  rep.actor_flight = contacts.rate > 0 ? contacts.flightFrames() / contacts.rate : 0.0;
  for (const ContactPhase& f : contacts.flightPhases())
    rep.actor_flight_phases.push_back({f.begin / contacts.rate, f.end / contacts.rate});
  rep.speed = o.speed;
  rep.froude_timing = o.froude_timing;
  rep.leg_scale = out.landmarks.leg_scale;
  rep.playback_speed = playback;
  for (int s = 0; s < 2; ++s) {
    rep.actor_steps[s] = contacts.steps(s);
    for (const ContactPhase& c : contacts.phases[s])
      if (c.stance) rep.actor_stance[s].push_back({c.begin / contacts.rate, c.end / contacts.rate});
  }
  if (rep.lost && out.landmarks.tasks == TaskMode::WholeBody)
    rep.reasons.push_back(
        "converted as a whole-body motion (the torso follows the actor's pelvis): --tasks upper-body "
        "keeps the torso over the planted feet and the arms relative to the trunk");
  const ik::IkSummary& s = out.ik_summary;
  rep.ik_hand_error_median[0] = s.hand_error_median[0];
  rep.ik_hand_error_median[1] = s.hand_error_median[1];
  rep.ik_hand_error_p95[0] = s.hand_error_p95[0];
  rep.ik_hand_error_p95[1] = s.hand_error_p95[1];
  rep.ik_min_capsule_distance = s.min_capsule_distance;
  rep.ik_not_converged = s.not_converged;
  rep.ik_torso_limited = s.torso_limited;
  rep.ik_legs_unreachable = s.legs_unreachable;
  rep.collision_margin = o.ik.collision_margin;
  if (s.min_capsule_pair >= 0 && s.min_capsule_pair < static_cast<int>(robot.capsule_pairs.size())) {
    const auto [i, k] = robot.capsule_pairs[static_cast<size_t>(s.min_capsule_pair)];
    rep.ik_min_capsule_index[0] = i;
    rep.ik_min_capsule_index[1] = k;
    rep.ik_min_capsule_links[0] = robot.config.capsules[static_cast<size_t>(i)].link;
    rep.ik_min_capsule_links[1] = robot.config.capsules[static_cast<size_t>(k)].link;
    rep.ik_min_capsule_at = out.trajectory.rate > 0 ? s.min_capsule_sample / out.trajectory.rate : 0.0;
  }
  addClearanceReason(rep);
  return out;
}

}  // namespace mrac
