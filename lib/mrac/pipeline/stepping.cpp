#include "mrac/pipeline/stepping.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "mrac/kinematics.hpp"

namespace mrac {

ik::SteppingSchedule steppingIk(const Robot& robot, ClipOutput& out, const ik::IkOptions& ik_options,
                                const ik::StepProgress& progress, FeasibilityReport::Stepping& figures) {
  const FootPlan plan = planFootsteps(out.landmarks, robot);
  ik::SteppingSchedule schedule;
  out.trajectory =
      ik::solveSteppingIk(robot, out.landmarks, plan, ik_options, ik::SteppingOptions(), schedule, progress);
  figures = FeasibilityReport::Stepping();
  figures.used = true;
  for (int s = 0; s < 2; ++s) {
    figures.footholds[s] = static_cast<int>(plan.holds[s].size());
    figures.unreachable_frames[s] = plan.unreachable_frames[s];
    figures.max_reach[s] = plan.max_reach[s];
  }
  figures.torso_lowered = schedule.lowered;
  figures.max_torso_lowering = schedule.max_lowering;
  figures.legs_unreachable = schedule.unreachable;
  return schedule;
}

double stanceDrift(const Robot& robot, const ClipResult& r, const ik::SteppingSchedule& schedule) {
  const Model& m = robot.model;
  Data data(m);
  double drift = 0;
  const int n = std::min(r.steps(), schedule.size());
  for (int k = 0; k < n; ++k) {
    if (!schedule.stance[0][k] && !schedule.stance[1][k]) continue;
    forwardKinematics(m, data, r.q[k]);
    for (int s = 0; s < 2; ++s)
      if (schedule.stance[s][k])
        drift = std::max(drift, (framePlacement(m, data, robot.feet[s].sole_frame).p - schedule.sole[s][k].p).norm());
  }
  return drift;
}

namespace {
// The least share of the load on each standing foot in double support (keepMinimumShare): a landed foot
// the paper's split leaves unloaded (the ZMP still on the other sole) hovers in a replay, its corners off
// the floor, for the 0.2 s until the ZMP reaches it (docs/stepping.md).
constexpr double kSteppingMinFootShare = 0.1;

// One run of the filter over a stepping reference, each step on its own support (with the torso
// preview when given): out.result with the stance per step, out.report with the reference past a
// loss (record_reference false: the reference's q, v, a are not copied in). correction: d_k of every step
// (zmp_preview.hpp) against that step's shrunk support, for planning a preview.
void runStepping(const Robot& robot, const ik::JointTrajectory& ref, const ik::SteppingSchedule& schedule,
                 const PipelineOptions& o, const TorsoPreview* preview, bool record_reference, ClipOutput& out,
                 std::vector<Vec2>* correction) {
  const auto t0 = std::chrono::steady_clock::now();
  FilterOptions fo = o.filter;
  fo.dt = 1.0 / ref.rate;
  fo.reference_torques = true;
  fo.optimise_staggered = true;
  fo.min_foot_share = kSteppingMinFootShare;
  MracFilter filter(robot, fo);
  filter.reset(ref.q[0], ref.v[0]);
  ClipRecorder rec(robot, ref.rate, ref.size(), record_reference);
  auto feet = [&](int k) {
    const bool stance[2] = {schedule.stance[0][k] != 0, schedule.stance[1][k] != 0};
    const Pose sole[2] = {schedule.sole[0][k], schedule.sole[1][k]};
    const Vec6 tw[2] = {schedule.sole_velocity[0][k], schedule.sole_velocity[1][k]};
    const Vec6 ac[2] = {schedule.sole_acceleration[0][k], schedule.sole_acceleration[1][k]};
    filter.setFeet(stance, sole, tw, ac);
    if (preview) filter.setTorsoPreview(preview->p[k], preview->v[k], preview->a[k]);
  };
  if (correction) correction->assign(ref.size(), Vec2::Zero());
  auto keep = [&](int k, const FilterStep& st) {
    if (!correction) return;
    const ZmpResult& z = st.zmp_reference;
    Vec2 d = zmpCorrection(filter.supportShrunk().shrunk(o.preview_options.margin), z.p.head<2>(), z.supported);
    // No more than the torso's offset limit: a larger correction (the reference ZMP metres off where its
    // vertical force nears 0) cannot be made, and planned in full it would pull the torso past the limit
    // long before it.
    if (d.norm() > fo.max_torso_offset) d *= fo.max_torso_offset / d.norm();
    (*correction)[k] = d;
  };
  int lost_at = -1;
  std::string lost_reason;
  for (int k = 0; k < ref.size(); ++k) {
    feet(k);
    const FilterStep& st = filter.step(ref.q[k], ref.v[k], ref.a[k]);
    if (st.lost) {
      lost_at = k;
      lost_reason = st.lost_reason;
      break;
    }
    keep(k, st);
    rec.record(k / ref.rate, st, ref.q[k], ref.v[k], ref.a[k]);
    if (o.progress) o.progress("filter", k + 1, ref.size());
  }
  if (o.progress) o.progress("filter", ref.size(), ref.size());
  out.result = std::move(rec.result());
  ClipResult& r = out.result;
  r.lead_in = ref.lead_in;
  r.stance = Table(2);
  r.stance.resizeRows(r.steps());
  for (int k = 0; k < r.steps(); ++k)
    for (int s = 0; s < 2; ++s) r.stance[k](s) = schedule.stance[s][k];
  out.seconds_filter += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.report = assessFeasibility(robot, r, fo.support_margin, o.feasibility);
  FeasibilityReport& rep = out.report;
  rep.reference_duration = ref.size() / ref.rate;
  if (lost_at >= 0) {
    for (int k = lost_at; k < ref.size(); ++k) {  // the reference past the loss, on its own supports
      feet(k);
      const FilterStep& st = filter.step(ref.q[k], ref.v[k], ref.a[k]);
      keep(k, st);
      const ZmpResult& z = st.zmp_reference;
      addReferenceStep(rep, z.supported, st.reference_distance,
                       z.supported ? filter.support().signedDistance(z.p.head<2>()) : INFINITY, fo.dt);
      addReferenceTorques(rep, robot.model, st.tau_reference);
    }
    rep.stepping.used = true;  // the loss's wording (the footholds' supports, not standing in place)
    markLost(rep, lost_at / ref.rate, lost_reason);
  }
  if (preview) recordPreview(rep, *preview);
}
}  // namespace

void filterStepping(const Robot& robot, const ik::JointTrajectory& ref, const ik::SteppingSchedule& schedule,
                    const PipelineOptions& o, const FeasibilityReport::Stepping& figures, ClipOutput& out,
                    ik::JointTrajectory* adopt) {
  if (ref.size() == 0) throw std::invalid_argument("the reference trajectory is empty");
  if (schedule.size() != ref.size())
    throw std::invalid_argument("the stepping schedule has " + std::to_string(schedule.size()) +
                                " samples for a reference of " + std::to_string(ref.size()));
  const bool plan = o.preview != PreviewMode::Off;
  std::vector<Vec2> correction;
  runStepping(robot, ref, schedule, o, nullptr, adopt == nullptr, out, plan ? &correction : nullptr);
  // The torso preview over the stepping supports (gait initiation: a clip that starts mid-walk asks
  // the standing robot for the actor's speed within the lead-in): planned as filterTrajectory's, the
  // correction of each step against that step's support; kept when it balances, or when both lose
  // balance and it loses later.
  if (plan && (o.preview == PreviewMode::On || out.report.lost || out.report.foot_unloaded_time > 0)) {
    FilterOptions fo = o.filter;
    fo.dt = 1.0 / ref.rate;
    MracFilter probe(robot, fo);  // the ground the filter has at the first reference state
    probe.reset(ref.q[0], ref.v[0]);
    const TorsoPreview preview = planTorsoPreview(robot, correction, probe.groundHeight(), fo.dt, o.preview_options);
    ClipOutput second;
    runStepping(robot, ref, schedule, o, &preview, adopt == nullptr, second, nullptr);
    out.seconds_filter += second.seconds_filter;
    const FeasibilityReport& a = out.report;
    const FeasibilityReport& b = second.report;
    const bool better = o.preview == PreviewMode::On ||
                        (!b.lost && (a.lost || b.foot_unloaded_time < a.foot_unloaded_time)) ||
                        (a.lost && b.lost && b.lost_at > a.lost_at);
    if (better) keepPreviewedRun(out, second);
  }
  out.report.preview_mode = previewModeName(o.preview);
  ClipResult& r = out.result;
  FeasibilityReport& rep = out.report;
  rep.stepping = figures;
  rep.stepping.max_stance_drift = stanceDrift(robot, r, schedule);
  for (int k = 0; k < r.steps(); ++k) {
    const int n = schedule.stance[0][k] + schedule.stance[1][k];
    (n == 2 ? rep.stepping.double_support_time : rep.stepping.single_support_time) += n > 0 ? 1.0 / ref.rate : 0.0;
  }
  if (adopt && r.reference_tau.rows() == r.steps()) {
    r.reference_q = std::move(adopt->q);
    r.reference_v = std::move(adopt->v);
    r.reference_a = std::move(adopt->a);
    for (Table* t : {&r.reference_q, &r.reference_v, &r.reference_a}) t->resizeRows(r.steps());
  }
}

}  // namespace mrac
