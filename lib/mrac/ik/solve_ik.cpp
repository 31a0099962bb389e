#include "mrac/ik/solve_ik.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "mrac/configuration.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/trajectory_smoothing.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::ik {

namespace {
double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

double quantile(std::vector<double> x, double p) {
  if (x.empty()) return 0.0;
  std::sort(x.begin(), x.end());
  const double pos = p * (x.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - i;
  return i + 1 < x.size() ? x[i] * (1 - f) + x[i + 1] * f : x[i];
}
}  // namespace

Ends resamplingEnds(const IkOptions& options) {
  Ends ends;
  ends.lead_in = options.lead_in + options.lead_in_ramp;
  ends.ramp = options.lead_in_ramp;
  ends.lead_out = options.lead_out;
  ends.return_to_start = options.return_to_standing;
  ends.return_speed = options.return_speed;
  ends.return_angular_speed = options.return_angular_speed;
  ends.hold = options.hold;
  return ends;
}

JointTrajectory solveIk(const Robot& robot, const LandmarkMotion& motion, const IkOptions& options,
                        const StepProgress& progress, IkSummary* summary, std::shared_ptr<RowSpill> spill) {
  options.validate();
  LandmarkMotion filtered = motion;
  return solveIkInPlace(robot, filtered, options, progress, summary, std::move(spill));
}

JointTrajectory solveIkInPlace(const Robot& robot, LandmarkMotion& motion, const IkOptions& options,
                               const StepProgress& progress, IkSummary* summary, std::shared_ptr<RowSpill> spill) {
  options.validate();
  const Model& m = robot.model;
  const double dt = 1.0 / options.rate;
  smoothLandmarksInPlace(motion, options.landmark_smoothing);
  const LandmarkMotion& filtered = motion;
  const LandmarkInterpolator interp(filtered, robotLandmarks(robot, robot.standing_q), resamplingEnds(options));
  const int N = static_cast<int>(std::floor(interp.duration() * options.rate + 1e-9)) + 1;  // CCLIK samples

  JointTrajectory out;
  out.robot = robot.config.name;
  out.source = motion.source;  // hand errors below are against the filtered landmarks
  out.rate = options.rate;
  out.lead_in = interp.leadIn();

  Cclik ik(robot, options);
  ik.reset(robot.standing_q);
  const std::vector<int>& ub = ik.upperBodyJoints();
  const int nu = static_cast<int>(ub.size());
  const int knots = std::max(1, static_cast<int>(std::lround(options.smoothing_width * options.rate)));
  const BsplineKernel kernel(options.smoothing_degree, knots, dt);
  const int L = kernel.halfWidth();

  // The rings: sample k in slot k mod W, W = 2L + 1 (the kernel's reach).
  struct Slot {
    VecX raw, y;  // the CCLIK's q; y = [p_B, ψθφ (yaw unwrapped), upper body], blended
    IkFrameStatus status;
    Pose torso_target;
  };
  const int W = 2 * L + 1;
  std::vector<Slot> ring(static_cast<size_t>(W));
  for (Slot& s : ring) s.raw.resize(m.nq), s.y.resize(6 + nu);
  auto slot = [&](int k) -> Slot& { return ring[static_cast<size_t>(k % W)]; };

  // The hold: the CCLIK's posture blended to the standing posture exactly (minimum jerk, then standing),
  // so every trajectory ends at rest where it started. The blend takes at least 60 % of the hold, and
  // long enough that its peak rates (1.875 d/T, 5.77 d/T²) stay within half of each joint's velocity
  // limit and of the acceleration bounds; the trajectory is extended when the hold is too short for it.
  // The start likewise: the first 0.1 s blends from the standing posture exactly, so the trajectory
  // starts at rest (4 mrad/s at the first sample otherwise: the smoothing kernel at the boundary). The
  // lead-in has hardly begun then (its minimum jerk is at 0.9 % of its way at 0.1 s of 1 s): a longer
  // blend compresses the IK's motion and then releases it faster (v/vmax 1.24 on the punch at 0.39 s).
  const bool hold = options.return_to_standing && options.hold > 0;
  VecX yst(6 + nu);
  {
    const Pose X = basePose(robot.standing_q);
    yst.head<3>() = X.p;
    yst.segment<3>(3) = zyxAngles(X.R);
    for (int c = 0; c < nu; ++c) yst(6 + c) = robot.standing_q(m.jointQ(ub[c]));
  }
  const double ts = std::min(0.1, 0.3 * interp.leadIn());
  const double t0 = interp.holdStart();
  const int k0 = std::min(N - 1, static_cast<int>(std::ceil(t0 / dt)));
  double blend = 0;
  int total = N;  // samples of the output: N, or more when the hold is extended (known at k0)
  Slot last;  // sample N − 1 before the hold's blend (the extension repeats it)
  double yaw_before = 0;  // the unwrapped yaw of the previous sample, before the blends

  // Sample k into its slot: the CCLIK's (k < N) or the last one repeated (the extension), then blended.
  LandmarkFrame frame;
  auto produce = [&](int k) {
    Slot& s = slot(k);
    if (k < N) {
      if (k == 0) {
        s.raw = robot.standing_q;
        s.status = IkFrameStatus();
        s.torso_target = basePose(robot.standing_q);
      } else {
        interp.at(k * dt, frame);
        s.raw = ik.step(frame);
        s.status = ik.status();
        s.torso_target = ik.torsoTarget();
        if (k == 1) slot(0).status = s.status;
        if (progress) progress(k, N);
      }
      const Pose X = basePose(s.raw);
      s.y.head<3>() = X.p;
      Vec3 ypr = zyxAngles(X.R);
      if (k > 0) ypr(0) = yaw_before + wrapPi(ypr(0) - yaw_before);
      yaw_before = ypr(0);
      s.y.segment<3>(3) = ypr;
      for (int c = 0; c < nu; ++c) s.y(6 + c) = s.raw(m.jointQ(ub[c]));
      if (hold && k * dt < ts) {
        const double x = k * dt / ts, sg = x * x * x * (10 - 15 * x + 6 * x * x);
        VecX start = yst;
        start(3) = s.y(3) + wrapPi(yst(3) - s.y(3));
        s.y = start + sg * (s.y - start);
      }
      if (k == N - 1) last = s;
    } else {
      s = last;
    }
    if (!hold) return;
    if (k == k0) {
      blend = 0.6 * options.hold;
      for (int c = 0; c < 6 + nu; ++c) {
        const double d = std::abs(c == 3 ? wrapPi(yst(c) - s.y(c)) : yst(c) - s.y(c));
        const double amax = 0.5 * (c < 3   ? options.torso_max_acceleration
                                   : c < 6 ? options.torso_max_angular_acceleration
                                           : options.max_acceleration);
        blend = std::max(blend, std::sqrt(5.78 * d / amax));
        if (c >= 6) {
          blend = std::max(blend, 1.875 * d / (0.5 * robot.velocity_bound[ub[c - 6]]));
        }
      }
      const int need = static_cast<int>(std::ceil((t0 + blend + 0.4 * options.hold) / dt)) + 1;
      total = std::max(N, need);
    }
    const double t = k * dt;
    if (t <= t0) return;
    const double x = std::min(1.0, (t - t0) / blend), sg = x * x * x * (10 - 15 * x + 6 * x * x);
    VecX target = yst;
    target(3) = s.y(3) + wrapPi(yst(3) - s.y(3));  // the standing yaw, unwrapped next to this sample's
    s.y = (1 - sg) * s.y + sg * target;
  };

  // The output tables grow a row at a time; their capacity (untouched, so not resident) is reserved
  // for an extension of up to a quarter of the clip or 10 s, so the extension found at k0 does not
  // move them (a copy of the whole trajectory at the IK's peak otherwise). Spilled: one block of
  // samples [q v a] in memory, appended to the spill when full.
  out.q = Table(m.nq);
  out.v = Table(m.nv);
  out.a = Table(m.nv);
  const int width = m.nq + 2 * m.nv;
  std::vector<double> block;
  VecX q_row(m.nq), v_row(m.nv), a_row(m.nv);
  if (spill) {
    block.reserve(static_cast<size_t>(TrajectoryRows::kBlock) * width);
    out.spill = spill;
  } else {
    const int capacity = N + std::max(N / 4, static_cast<int>(std::ceil(10.0 / dt)));
    for (Table* t : {&out.q, &out.v, &out.a}) t->reserve(capacity);
  }
  if (!summary) out.status.reserve(static_cast<size_t>(N)), out.torso_target.reserve(static_cast<size_t>(N));
  std::optional<IkSummaryAccumulator> acc;
  if (summary) acc.emplace(robot);

  // 4–6 per output sample k, once samples up to k + L are made: the smoothing over the ring, the base
  // from the smoothed angles, the legs from double support, and the re-evaluation of the output (its
  // own CCLIK for the capsules, its own Data and landmark frame: the producer's are in use).
  DoubleSupport ds(robot, robot.standing_q);
  Cclik clearance(robot, options);
  Data data(m), data_eval(m);
  LandmarkFrame frame_eval;
  const int hand_frame[2] = {robot.taskFrame("r_hand"), robot.taskFrame("l_hand")};
  const int hand_lm[2] = {static_cast<int>(Landmark::RHand), static_cast<int>(Landmark::LHand)};
  auto sample = [&](int i) -> const VecX& { return slot(i).y; };
  VecX ysk, ydk, yddk;
  int made = 0;  // samples produced
  for (int k = 0; k < total; ++k) {
    while (made < total && made <= k + L) produce(made++);
    smoothSampleOf(kernel, total, k, sample, ysk, ydk, yddk);
    Slot& s = slot(k);
    const Vec3 ypr = ysk.segment<3>(3), dypr = ydk.segment<3>(3), ddypr = yddk.segment<3>(3);
    const double cpsi = std::cos(ypr(0)), spsi = std::sin(ypr(0)), cth = std::cos(ypr(1)), sth = std::sin(ypr(1));
    const Vec3 e1 = Vec3::UnitZ(), e2(-spsi, cpsi, 0), e3(cpsi * cth, spsi * cth, -sth);
    const Vec3 w = dypr(0) * e1 + dypr(1) * e2 + dypr(2) * e3;
    const Vec3 wzy = dypr(0) * e1 + dypr(1) * e2;
    const Vec3 wd =
        ddypr(0) * e1 + ddypr(1) * e2 + ddypr(2) * e3 + dypr(1) * dypr(0) * e1.cross(e2) + dypr(2) * wzy.cross(e3);
    const Pose X(zyxRotation(ypr), ysk.head<3>());
    if (!spill) {
      out.q.resizeRows(k + 1);
      out.v.resizeRows(k + 1);
      out.a.resizeRows(k + 1);
    }
    Eigen::Map<VecX> q(spill ? q_row.data() : out.q[k].data(), m.nq);
    q = s.raw;
    for (int c = 0; c < nu; ++c) q(m.jointQ(ub[c])) = ysk(6 + c);
    ds.solve(X, q);
    const Pose Xq = basePose(q);  // = X for square legs
    Vec6 vB, aB;
    vB.head<3>() = Xq.R.transpose() * w;
    vB.tail<3>() = Xq.R.transpose() * ydk.head<3>();
    aB.head<3>() = Xq.R.transpose() * wd;
    aB.tail<3>() = Xq.R.transpose() * yddk.head<3>() - vB.head<3>().cross(vB.tail<3>());
    Eigen::Map<VecX> v(spill ? v_row.data() : out.v[k].data(), m.nv), a(spill ? a_row.data() : out.a[k].data(), m.nv);
    v.setZero();
    a.setZero();
    for (int c = 0; c < nu; ++c) {
      v(m.jointV(ub[c])) = ydk(6 + c);
      a(m.jointV(ub[c])) = yddk(6 + c);
    }
    ds.velocities(q, vB, v);
    ds.accelerations(q, v, aB, a, data);

    IkFrameStatus& st = s.status;
    interp.at(k * dt, frame_eval);
    st.min_capsule_distance = clearance.capsuleClearance(q, nullptr, &st.min_capsule_pair);
    ds.soleErrors(q, st.foot_position_error, st.foot_rotation_error);
    forwardKinematics(m, data_eval, q);
    const Pose X_WB = basePose(q);
    const Pose X_ref = options.tasks_relative_to_pelvis ? s.torso_target : X_WB;
    st.converged = true;
    for (int h = 0; h < 2; ++h) {
      st.hand_error[h] = st.hand_error_local[h] = -1;
      if (hand_frame[h] < 0 || !frame_eval.valid[hand_lm[h]]) continue;
      const Vec3 p = framePlacement(m, data_eval, hand_frame[h]).p;
      st.hand_error[h] = (p - frame_eval.p[hand_lm[h]]).norm();
      st.hand_error_local[h] = (X_WB.inverse().act(p) - X_ref.inverse().act(frame_eval.p[hand_lm[h]])).norm();
      if (st.hand_error_local[h] > options.converged_tolerance) st.converged = false;
    }
    if (acc) {
      acc->add(st, q, v);
    } else {
      out.status.push_back(st);
      out.torso_target.push_back(s.torso_target);
    }
    if (spill) {
      block.insert(block.end(), q.data(), q.data() + m.nq);
      block.insert(block.end(), v.data(), v.data() + m.nv);
      block.insert(block.end(), a.data(), a.data() + m.nv);
      if (block.size() == static_cast<size_t>(TrajectoryRows::kBlock) * width || k + 1 == total) {
        spill->append(block.data(), block.size());
        block.clear();
      }
      out.spilled_samples = k + 1;
    }
  }
  if (acc) *summary = acc->finish();
  if (progress) progress(N, N);
  return out;
}

TrajectoryRows::TrajectoryRows(const JointTrajectory& t) : t_(t), nq_(t.q.cols), nv_(t.v.cols) {}

TrajectoryRows::Row TrajectoryRows::at(int k) {
  if (!t_.spill) return {t_.q[k], t_.v[k], t_.a[k]};
  const int width = nq_ + 2 * nv_;
  if (k < first_ || k >= first_ + count_) {
    first_ = k - k % kBlock;
    count_ = std::min(kBlock, t_.spilled_samples - first_);
    block_.resize(static_cast<size_t>(count_) * width);
    t_.spill->read(static_cast<size_t>(first_) * width, block_.data(), block_.size());
  }
  const double* row = block_.data() + static_cast<size_t>(k - first_) * width;
  return {Eigen::Map<const VecX>(row, nq_), Eigen::Map<const VecX>(row + nq_, nv_),
          Eigen::Map<const VecX>(row + nq_ + nv_, nv_)};
}

IkSummaryAccumulator::IkSummaryAccumulator(const Robot& robot) : robot_(robot) {
  s_.min_capsule_distance = std::numeric_limits<double>::infinity();
}

void IkSummaryAccumulator::add(const IkFrameStatus& st, const Eigen::Ref<const VecX>& q,
                               const Eigen::Ref<const VecX>& v) {
  const Model& m = robot_.model;
  const int k = s_.samples++;
  s_.not_converged += st.converged ? 0 : 1;
  for (int h = 0; h < 2; ++h)
    if (st.hand_error[h] >= 0) hand_error_[h].push_back(st.hand_error[h]);
  if (st.min_capsule_distance < s_.min_capsule_distance) {
    s_.min_capsule_pair = st.min_capsule_pair;
    s_.min_capsule_sample = k;
  }
  s_.min_capsule_distance = std::min(s_.min_capsule_distance, st.min_capsule_distance);
  s_.max_foot_position_error = std::max(s_.max_foot_position_error, st.foot_position_error);
  s_.max_foot_rotation_error = std::max(s_.max_foot_rotation_error, st.foot_rotation_error);
  s_.torso_limited += (st.torso_orientation_limited || st.torso_position_limited || st.torso_height_limited) ? 1 : 0;
  s_.legs_unreachable += st.legs_unreachable ? 1 : 0;
  s_.torso_held += st.torso_held ? 1 : 0;
  s_.qp_fallback += st.qp_fallback ? 1 : 0;
  for (int j = 0; j < m.nj; ++j) {
    const double qj = q(m.jointQ(j));
    if (m.bounded[j]) s_.max_limit_violation = std::max({s_.max_limit_violation, m.lower[j] - qj, qj - m.upper[j]});
    if (m.velocity_limit[j] > 0)
      s_.max_velocity_ratio = std::max(s_.max_velocity_ratio, std::abs(v(m.jointV(j))) / m.velocity_limit[j]);
  }
}

IkSummary IkSummaryAccumulator::finish() const {
  IkSummary s = s_;
  for (int h = 0; h < 2; ++h) {
    s.hand_error_median[h] = quantile(hand_error_[h], 0.5);
    s.hand_error_p95[h] = quantile(hand_error_[h], 0.95);
  }
  return s;
}

IkSummary summarize(const Robot& robot, const JointTrajectory& tr) {
  IkSummaryAccumulator acc(robot);
  for (int k = 0; k < tr.size(); ++k) acc.add(tr.status[static_cast<size_t>(k)], tr.q[k], tr.v[k]);
  return acc.finish();
}

}  // namespace mrac::ik
