#include "mrac/ik/solve_ik.hpp"

#include <algorithm>
#include <cmath>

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
                        const StepProgress& progress) {
  options.validate();
  LandmarkMotion filtered = motion;
  return solveIkInPlace(robot, filtered, options, progress);
}

JointTrajectory solveIkInPlace(const Robot& robot, LandmarkMotion& motion, const IkOptions& options,
                               const StepProgress& progress) {
  options.validate();
  const Model& m = robot.model;
  const double dt = 1.0 / options.rate;
  smoothLandmarksInPlace(motion, options.landmark_smoothing);
  const LandmarkMotion& filtered = motion;
  const LandmarkInterpolator interp(filtered, robotLandmarks(robot, robot.standing_q), resamplingEnds(options));
  int N = static_cast<int>(std::floor(interp.duration() * options.rate + 1e-9)) + 1;

  JointTrajectory out;
  out.robot = robot.config.name;
  out.source = motion.source;  // hand errors below are against the filtered landmarks
  out.rate = options.rate;
  out.lead_in = interp.leadIn();

  // 1–2. CCLIK at the control rate.
  Cclik ik(robot, options);
  ik.reset(robot.standing_q);
  std::vector<VecX> raw(N);
  out.status.resize(N);
  out.torso_target.resize(N);
  LandmarkFrame frame;
  raw[0] = robot.standing_q;
  out.torso_target[0] = basePose(robot.standing_q);
  for (int k = 1; k < N; ++k) {
    interp.at(k * dt, frame);
    raw[k] = ik.step(frame);
    out.status[k] = ik.status();
    out.torso_target[k] = ik.torsoTarget();
    if (progress) progress(k, N);
  }
  if (N > 1) out.status[0] = out.status[1];

  // 3. Smoothing of [p_B, ψθφ, upper body].
  const std::vector<int>& ub = ik.upperBodyJoints();
  const int nu = static_cast<int>(ub.size());
  std::vector<VecX> y(N);
  for (int k = 0; k < N; ++k) {
    y[k].resize(6 + nu);
    const Pose X = basePose(raw[k]);
    y[k].head<3>() = X.p;
    Vec3 ypr = zyxAngles(X.R);
    if (k > 0) ypr(0) = y[k - 1](3) + wrapPi(ypr(0) - y[k - 1](3));
    y[k].segment<3>(3) = ypr;
    for (int c = 0; c < nu; ++c) y[k](6 + c) = raw[k](m.jointQ(ub[c]));
  }
  // The hold: the CCLIK's posture blended to the standing posture exactly (minimum jerk, then standing),
  // so every trajectory ends at rest where it started. The blend takes at least 60 % of the hold, and
  // long enough that its peak rates (1.875 d/T, 5.77 d/T²) stay within half of each joint's velocity
  // limit and of the acceleration bounds; the trajectory is extended when the hold is too short for it.
  if (options.return_to_standing && options.hold > 0) {
    VecX yst(6 + nu);
    const Pose X = basePose(robot.standing_q);
    yst.head<3>() = X.p;
    yst.segment<3>(3) = zyxAngles(X.R);
    for (int c = 0; c < nu; ++c) yst(6 + c) = robot.standing_q(m.jointQ(ub[c]));
    // The start likewise: the first 0.1 s blends from the standing posture exactly, so the trajectory
    // starts at rest (4 mrad/s at the first sample otherwise: the smoothing kernel at the boundary). The
    // lead-in has hardly begun then (its minimum jerk is at 0.9 % of its way at 0.1 s of 1 s): a longer
    // blend compresses the IK's motion and then releases it faster (v/vmax 1.24 on the punch at 0.39 s).
    const double ts = std::min(0.1, 0.3 * interp.leadIn());
    for (int k = 0; k < N && k * dt < ts; ++k) {
      const double x = k * dt / ts, sg = x * x * x * (10 - 15 * x + 6 * x * x);
      VecX start = yst;
      start(3) = y[k](3) + wrapPi(yst(3) - y[k](3));
      y[k] = start + sg * (y[k] - start);
    }
    const double t0 = interp.holdStart();
    const int k0 = std::min(N - 1, static_cast<int>(std::ceil(t0 / dt)));
    double blend = 0.6 * options.hold;
    for (int c = 0; c < 6 + nu; ++c) {
      const double d = std::abs(c == 3 ? wrapPi(yst(c) - y[k0](c)) : yst(c) - y[k0](c));
      const double amax = 0.5 * (c < 3   ? options.torso_max_acceleration
                                 : c < 6 ? options.torso_max_angular_acceleration
                                         : options.max_acceleration);
      blend = std::max(blend, std::sqrt(5.78 * d / amax));
      if (c >= 6) {
        blend = std::max(blend, 1.875 * d / (0.5 * robot.velocity_bound[ub[c - 6]]));
      }
    }
    const int need = static_cast<int>(std::ceil((t0 + blend + 0.4 * options.hold) / dt)) + 1;
    for (int k = N; k < need; ++k) {  // the hold made longer: the last sample repeated
      y.push_back(y.back());
      raw.push_back(raw.back());
      out.status.push_back(out.status.back());
      out.torso_target.push_back(out.torso_target.back());
    }
    N = std::max(N, need);
    for (int k = 0; k < N; ++k) {
      const double t = k * dt;
      if (t <= t0) continue;
      const double x = std::min(1.0, (t - t0) / blend), sg = x * x * x * (10 - 15 * x + 6 * x * x);
      VecX target = yst;
      target(3) = y[k](3) + wrapPi(yst(3) - y[k](3));  // the standing yaw, unwrapped next to this sample's
      y[k] = (1 - sg) * y[k] + sg * target;
    }
  }
  const int knots = std::max(1, static_cast<int>(std::lround(options.smoothing_width * options.rate)));
  const BsplineKernel kernel(options.smoothing_degree, knots, dt);

  // 4–5. Base from the smoothed angles, legs from double support. Each sample is smoothed where it is
  // used (no smoothed copy of the whole clip), and each raw sample becomes its output's q.
  DoubleSupport ds(robot, robot.standing_q);
  Data data(m);
  out.q = Table(m.nq);
  out.v = Table(m.nv);
  out.a = Table(m.nv);
  out.q.resizeRows(N);
  out.v.resizeRows(N);
  out.a.resizeRows(N);
  VecX ysk, ydk, yddk;
  for (int k = 0; k < N; ++k) {
    smoothSample(kernel, y, k, ysk, ydk, yddk);
    const Vec3 ypr = ysk.segment<3>(3), dypr = ydk.segment<3>(3), ddypr = yddk.segment<3>(3);
    const double cpsi = std::cos(ypr(0)), spsi = std::sin(ypr(0)), cth = std::cos(ypr(1)), sth = std::sin(ypr(1));
    const Vec3 e1 = Vec3::UnitZ(), e2(-spsi, cpsi, 0), e3(cpsi * cth, spsi * cth, -sth);
    const Vec3 w = dypr(0) * e1 + dypr(1) * e2 + dypr(2) * e3;
    const Vec3 wzy = dypr(0) * e1 + dypr(1) * e2;
    const Vec3 wd =
        ddypr(0) * e1 + ddypr(1) * e2 + ddypr(2) * e3 + dypr(1) * dypr(0) * e1.cross(e2) + dypr(2) * wzy.cross(e3);
    const Pose X(zyxRotation(ypr), ysk.head<3>());
    Eigen::Map<VecX> q = out.q[k];
    q = raw[k];
    raw[k] = VecX();
    for (int c = 0; c < nu; ++c) q(m.jointQ(ub[c])) = ysk(6 + c);
    ds.solve(X, q);
    const Pose Xq = basePose(q);  // = X for square legs
    Vec6 vB, aB;
    vB.head<3>() = Xq.R.transpose() * w;
    vB.tail<3>() = Xq.R.transpose() * ydk.head<3>();
    aB.head<3>() = Xq.R.transpose() * wd;
    aB.tail<3>() = Xq.R.transpose() * yddk.head<3>() - vB.head<3>().cross(vB.tail<3>());
    Eigen::Map<VecX> v = out.v[k], a = out.a[k];
    v.setZero();
    a.setZero();
    for (int c = 0; c < nu; ++c) {
      v(m.jointV(ub[c])) = ydk(6 + c);
      a(m.jointV(ub[c])) = yddk(6 + c);
    }
    ds.velocities(q, vB, v);
    ds.accelerations(q, v, aB, a, data);
  }
  std::vector<VecX>().swap(raw);
  std::vector<VecX>().swap(y);

  // 6. Re-evaluate the output.
  const int hand_frame[2] = {robot.taskFrame("r_hand"), robot.taskFrame("l_hand")};
  const int hand_lm[2] = {static_cast<int>(Landmark::RHand), static_cast<int>(Landmark::LHand)};
  for (int k = 0; k < N; ++k) {
    IkFrameStatus& s = out.status[k];
    interp.at(k * dt, frame);
    s.min_capsule_distance =
        ik.capsuleClearance(out.q[k], nullptr, &s.min_capsule_pair);  // runs forwardKinematics on ik's Data
    ds.soleErrors(out.q[k], s.foot_position_error, s.foot_rotation_error);
    forwardKinematics(m, data, out.q[k]);
    const Pose X_WB = basePose(out.q[k]);
    const Pose X_ref = options.tasks_relative_to_pelvis ? out.torso_target[k] : X_WB;
    s.converged = true;
    for (int h = 0; h < 2; ++h) {
      s.hand_error[h] = s.hand_error_local[h] = -1;
      if (hand_frame[h] < 0 || !frame.valid[hand_lm[h]]) continue;
      const Vec3 p = framePlacement(m, data, hand_frame[h]).p;
      s.hand_error[h] = (p - frame.p[hand_lm[h]]).norm();
      s.hand_error_local[h] = (X_WB.inverse().act(p) - X_ref.inverse().act(frame.p[hand_lm[h]])).norm();
      if (s.hand_error_local[h] > options.converged_tolerance) s.converged = false;
    }
  }
  if (progress) progress(N, N);
  return out;
}

IkSummary summarize(const Robot& robot, const JointTrajectory& tr) {
  const Model& m = robot.model;
  IkSummary s;
  s.samples = tr.size();
  s.min_capsule_distance = std::numeric_limits<double>::infinity();
  std::vector<double> he[2];
  for (int k = 0; k < tr.size(); ++k) {
    const IkFrameStatus& st = tr.status[k];
    s.not_converged += st.converged ? 0 : 1;
    for (int h = 0; h < 2; ++h)
      if (st.hand_error[h] >= 0) he[h].push_back(st.hand_error[h]);
    if (st.min_capsule_distance < s.min_capsule_distance) {
      s.min_capsule_pair = st.min_capsule_pair;
      s.min_capsule_sample = k;
    }
    s.min_capsule_distance = std::min(s.min_capsule_distance, st.min_capsule_distance);
    s.max_foot_position_error = std::max(s.max_foot_position_error, st.foot_position_error);
    s.max_foot_rotation_error = std::max(s.max_foot_rotation_error, st.foot_rotation_error);
    s.torso_limited += (st.torso_orientation_limited || st.torso_position_limited || st.torso_height_limited) ? 1 : 0;
    s.legs_unreachable += st.legs_unreachable ? 1 : 0;
    s.torso_held += st.torso_held ? 1 : 0;
    s.qp_fallback += st.qp_fallback ? 1 : 0;
    for (int j = 0; j < m.nj; ++j) {
      const double q = tr.q[k](m.jointQ(j));
      if (m.bounded[j]) s.max_limit_violation = std::max({s.max_limit_violation, m.lower[j] - q, q - m.upper[j]});
      if (m.velocity_limit[j] > 0)
        s.max_velocity_ratio = std::max(s.max_velocity_ratio, std::abs(tr.v[k](m.jointV(j))) / m.velocity_limit[j]);
    }
  }
  for (int h = 0; h < 2; ++h) {
    s.hand_error_median[h] = quantile(he[h], 0.5);
    s.hand_error_p95[h] = quantile(he[h], 0.95);
  }
  return s;
}

}  // namespace mrac::ik
