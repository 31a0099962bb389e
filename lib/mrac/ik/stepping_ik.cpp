#include "mrac/ik/stepping_ik.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mrac/configuration.hpp"
#include "mrac/ik/double_support.hpp"
#include "mrac/ik/torso_reference.hpp"
#include "mrac/ik/trajectory_smoothing.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::ik {

void SteppingOptions::validate() const {
  if (!(min_knee_bend >= 0 && min_knee_bend < 1.5))
    throw std::invalid_argument("stepping options: min_knee_bend = " + std::to_string(min_knee_bend) +
                                " rad must be in [0, 1.5)");
  if (!(min_end_swing >= 0 && min_end_swing <= 2))
    throw std::invalid_argument("stepping options: min_end_swing = " + std::to_string(min_end_swing) +
                                " s must be in [0, 2]");
  if (!(max_flight_bridge >= 0 && max_flight_bridge <= 1))
    throw std::invalid_argument("stepping options: max_flight_bridge = " + std::to_string(max_flight_bridge) +
                                " s must be in [0, 1]");
}

namespace {
double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }
double yawOf(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }
Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// The leg geometry the torso placement needs: the hip in the base, the ankle in the sole frame, the
// hip–ankle reach r = √(l₁² + l₂² + 2 l₁ l₂ cos θ_min).
struct LegReach {
  Vec3 hip_B = Vec3::Zero();
  Vec3 ankle_S = Vec3::Zero();
  double reach = 0;
};

LegReach legReach(const Robot& robot, const LegChain& chain, int s, double min_knee) {
  const Model& m = robot.model;
  Data data(m);
  forwardKinematics(m, data, robot.standing_q);
  const ResolvedFoot& f = robot.feet[s];
  auto bodyOf = [&](int leg_index) {
    const int joint = f.leg_joints[static_cast<size_t>(leg_index)];
    for (int c = 0; c < chain.dof(); ++c)
      if (chain.joints[static_cast<size_t>(c)] == joint) return chain.bodies[static_cast<size_t>(c)];
    return chain.bodies.front();
  };
  const Vec3 hip = data.oMi[static_cast<size_t>(bodyOf(std::max(f.hip, 0)))].p;
  const Vec3 knee = data.oMi[static_cast<size_t>(bodyOf(std::max(f.knee, 0)))].p;
  const Pose ankle = framePlacement(m, data, f.ankle_frame);
  const Pose sole = framePlacement(m, data, f.sole_frame);
  LegReach r;
  r.hip_B = basePose(robot.standing_q).inverse().act(hip);
  r.ankle_S = sole.inverse().act(ankle.p);
  const double l1 = (hip - knee).norm(), l2 = (knee - ankle.p).norm();
  r.reach = std::sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * std::cos(min_knee));
  return r;
}

Vec3 projectBall(const Vec3& x, const Vec3& c, double r) {
  const Vec3 d = x - c;
  const double n = d.norm();
  return n <= r ? x : Vec3(c + d * (r / n));
}

// The point of Ball(c0, r0) ∩ Ball(c1, r1) nearest to x (Dykstra); when they do not meet, a point of
// the second ball near the first.
Vec3 projectTwoBalls(const Vec3& x0, const Vec3& c0, double r0, const Vec3& c1, double r1) {
  Vec3 x = x0, p = Vec3::Zero(), q = Vec3::Zero();
  for (int it = 0; it < 200; ++it) {
    const Vec3 y = projectBall(x + p, c0, r0);
    p = x + p - y;
    const Vec3 xn = projectBall(y + q, c1, r1);
    q = y + q - xn;
    const bool done = (xn - x).norm() < 1e-12;
    x = xn;
    if (done) break;
  }
  return x;
}
}  // namespace

JointTrajectory solveSteppingIk(const Robot& robot, const LandmarkMotion& motion, const FootPlan& plan,
                                const IkOptions& options, const SteppingOptions& stepping, SteppingSchedule& sched,
                                const StepProgress& progress) {
  options.validate();
  stepping.validate();
  const Model& m = robot.model;
  const int F = static_cast<int>(motion.frames.size());
  if (F == 0) throw std::invalid_argument("stepping IK: the motion has no frames");
  for (int s = 0; s < 2; ++s)
    if (static_cast<int>(plan.sole[s].size()) != F || static_cast<int>(plan.stance[s].size()) != F)
      throw std::invalid_argument("stepping IK: the footstep plan has " + std::to_string(plan.sole[s].size()) +
                                  " frames for a motion of " + std::to_string(F));
  const double dt = 1.0 / options.rate;
  Ends ends = resamplingEnds(options);
  ends.return_to_start = false;  // a walk ends where its last footholds are

  // 2. The start: the standing posture carried onto the frame-0 sole targets.
  DoubleSupport ds(robot, robot.standing_q);
  VecX q0 = robot.standing_q;
  {
    const Pose S0 = ds.sole(0), S1 = ds.sole(1);
    Pose T[2];  // a swinging foot: where it stands before the clip (1.)
    for (int s = 0; s < 2; ++s) {
      T[s] = plan.sole[s][0];
      if (plan.stance[s][0]) continue;
      if (!plan.holds[s].empty() && plan.holds[s].front().begin <= stepping.min_end_swing * motion.rate)
        T[s] = plan.sole[s][plan.holds[s].front().begin];
      else
        T[s] = Pose(rotZ(yawOf(T[s].R)), Vec3(T[s].p.x(), T[s].p.y(), 0.0));
    }
    const Pose T0 = T[0], T1 = T[1];
    const double yaw_st = std::atan2(S0.R(1, 0) + S1.R(1, 0), S0.R(0, 0) + S1.R(0, 0));
    const double yaw_tg = std::atan2(T0.R(1, 0) + T1.R(1, 0), T0.R(0, 0) + T1.R(0, 0));
    const Mat3 Rz = rotZ(yaw_tg - yaw_st);
    Vec3 c_st = 0.5 * (S0.p + S1.p), c_tg = 0.5 * (T0.p + T1.p);
    c_st.z() = c_tg.z() = 0;
    const Pose shift(Rz, c_tg - Rz * c_st);
    ds.setSoles(T0, T1);
    ds.solve(shift * basePose(robot.standing_q), q0);
  }
  const LandmarkMotion filtered = smoothLandmarks(motion, options.landmark_smoothing);
  const LandmarkInterpolator interp(filtered, robotLandmarks(robot, q0), ends);
  const int N = static_cast<int>(std::floor(interp.duration() * options.rate + 1e-9)) + 1;
  const double lead = interp.leadIn();
  const int knots = std::max(1, static_cast<int>(std::lround(options.smoothing_width * options.rate)));
  const BsplineKernel kernel(options.smoothing_degree, knots, dt);

  // 1. Sole targets per sample.
  sched = SteppingSchedule();
  sched.rate = options.rate;
  std::array<std::vector<VecX>, 2> ys;
  std::array<std::vector<Pose>, 2> holds;  // the foothold of a standing sample
  for (int s = 0; s < 2; ++s) {
    std::vector<VecX>& y = ys[s];
    y.assign(N, VecX(4));
    sched.stance[s].assign(N, 0);
    std::vector<Pose>& hold = holds[s];
    hold.resize(N);
    double yaw_prev = yawOf(plan.sole[s][0].R);
    // Before the clip and after it a foot that swings there stands: on its first (last) foothold when
    // that swing is shorter than min_end_swing (too short to step from anywhere else), else on the
    // ground below its first (last) sole target; the lead-in starts in double support.
    double stand_until = 0, stand_from = F - 1;  // clip frames
    Pose first = plan.sole[s][0], last = plan.sole[s][F - 1];
    first = Pose(rotZ(yawOf(first.R)), Vec3(first.p.x(), first.p.y(), 0.0));
    last = Pose(rotZ(yawOf(last.R)), Vec3(last.p.x(), last.p.y(), 0.0));
    if (!plan.stance[s][0] && !plan.holds[s].empty() &&
        plan.holds[s].front().begin <= stepping.min_end_swing * motion.rate) {
      stand_until = plan.holds[s].front().begin;
      first = plan.sole[s][plan.holds[s].front().begin];
    }
    if (!plan.stance[s][F - 1] && !plan.holds[s].empty() &&
        F - plan.holds[s].back().end <= stepping.min_end_swing * motion.rate) {
      stand_from = plan.holds[s].back().end - 1;
      last = plan.sole[s][plan.holds[s].back().end - 1];
    }
    for (int k = 0; k < N; ++k) {
      const double f_clip = (k * dt - lead) * motion.rate;
      const double f = std::clamp(f_clip, 0.0, static_cast<double>(F - 1));
      const bool before = f_clip < stand_until || (f_clip < 0 && !plan.stance[s][0]);
      const bool after = f_clip > stand_from || (f_clip > F - 1 && !plan.stance[s][F - 1]);
      if (before || after) {
        const Pose& E = before ? first : last;
        y[k].head<3>() = E.p;
        y[k](3) = yaw_prev + wrapPi(yawOf(E.R) - yaw_prev);
        yaw_prev = y[k](3);
        sched.stance[s][k] = 1;
        hold[k] = E;
        continue;
      }
      const int i = std::min(F - 1, static_cast<int>(std::floor(f)));
      const int j = std::min(F - 1, i + 1);
      const double u = f - i;
      const Pose& A = plan.sole[s][i];
      const Pose& B = plan.sole[s][j];
      const double ya = yaw_prev + wrapPi(yawOf(A.R) - yaw_prev);
      const double yb = ya + wrapPi(yawOf(B.R) - yawOf(A.R));
      y[k].head<3>() = (1 - u) * A.p + u * B.p;
      y[k](3) = (1 - u) * ya + u * yb;
      yaw_prev = y[k](3);
      if (plan.stance[s][i] && (u == 0 || plan.stance[s][j])) {
        sched.stance[s][k] = 1;
        hold[k] = plan.sole[s][i];
      }
    }
  }
  // A short flight between a lift-off and the other foot's landing (a walk's, seen by the thresholds'
  // hysteresis: tens of ms) is bridged: the foot that lifted stands on until the other lands.
  for (int kb = 1; kb < N;) {
    if (sched.stance[0][kb] || sched.stance[1][kb]) {
      ++kb;
      continue;
    }
    int ke = kb;
    while (ke < N && !sched.stance[0][ke] && !sched.stance[1][ke]) ++ke;
    const int s = sched.stance[0][kb - 1] ? 0 : 1;
    if ((ke - kb) * dt <= stepping.max_flight_bridge && ke < N) {
      for (int k = kb; k < ke; ++k) {
        sched.stance[s][k] = 1;
        holds[s][k] = holds[s][kb - 1];
      }
      ++sched.bridged;
    }
    kb = ke;
  }
  for (int s = 0; s < 2; ++s) {
    std::vector<VecX>& y = ys[s];
    const std::vector<Pose>& hold = holds[s];
    sched.sole[s].resize(N);
    sched.sole_velocity[s].assign(N, Vec6::Zero());
    sched.sole_acceleration[s].assign(N, Vec6::Zero());
    VecX y0, yd, ydd;
    for (int k = 0; k < N; ++k) {
      if (sched.stance[s][k]) {
        sched.sole[s][k] = hold[k];
        continue;
      }
      smoothSample(kernel, y, k, y0, yd, ydd);
      sched.sole[s][k] = Pose(rotZ(y0(3)), y0.head<3>());
      sched.sole_velocity[s][k] << 0, 0, yd(3), yd.head<3>();
      sched.sole_acceleration[s][k] << 0, 0, ydd(3), ydd.head<3>();
    }
    // A swing between two footholds: from rest to rest, C² with the stance on either side,
    //   horizontal and yaw  A + (B − A) m(σ),  m(σ) = 10σ³ − 15σ⁴ + 6σ⁵ (minimum jerk),
    //   height              A_z + (B_z − A_z) m(σ) + H b(σ),  b(σ) = 64 σ³ (1 − σ)³ (peak 1 at σ = ½),
    // σ = (k − k_b + 1) / (k_e − k_b + 1) over the swing's samples [k_b, k_e), H the plan's highest sole
    // point over the line from A to B (its clearance bump or the actor's lift). The actor's path in
    // between is not followed (its speed at the detected landing would be a jump into the stance).
    for (int kb = 0; kb < N;) {
      if (sched.stance[s][kb]) {
        ++kb;
        continue;
      }
      int ke = kb;
      while (ke < N && !sched.stance[s][ke]) ++ke;
      if (kb > 0 && ke < N) {
        const Pose& A = sched.sole[s][kb - 1];
        const Pose& B = sched.sole[s][ke];
        const double ya = yawOf(A.R), yb = ya + wrapPi(yawOf(B.R) - ya);
        const double T = (ke - kb + 1) * dt;
        double H = 0;
        for (int k = kb; k < ke; ++k) {
          const double sg = static_cast<double>(k - kb + 1) / (ke - kb + 1);
          H = std::max(H, y[k](2) - ((1 - sg) * A.p.z() + sg * B.p.z()));
        }
        for (int k = kb; k < ke; ++k) {
          const double sg = static_cast<double>(k - kb + 1) / (ke - kb + 1);
          const double m0 = sg * sg * sg * (10 - 15 * sg + 6 * sg * sg);
          const double m1 = 30 * sg * sg * (1 - sg) * (1 - sg) / T;
          const double m2 = 60 * sg * (1 - sg) * (1 - 2 * sg) / (T * T);
          const double u = sg * (1 - sg), du = 1 - 2 * sg;
          const double b0 = 64 * u * u * u, b1 = 192 * u * u * du / T, b2 = (384 * u * du * du - 384 * u * u) / (T * T);
          const Vec3 d = B.p - A.p;
          Vec3 p = A.p + m0 * d, v = m1 * d, a = m2 * d;
          p.z() += H * b0;
          v.z() += H * b1;
          a.z() += H * b2;
          sched.sole[s][k] = Pose(rotZ(ya + m0 * (yb - ya)), p);
          sched.sole_velocity[s][k] << 0, 0, m1 * (yb - ya), v;
          sched.sole_acceleration[s][k] << 0, 0, m2 * (yb - ya), a;
        }
      }
      kb = ke;
    }
  }

  // 3–4. Torso targets and the upper body (CCLIK), then the smoothing of [p_B, ψθφ, upper body].
  LegReach reach[2];
  for (int s = 0; s < 2; ++s) reach[s] = legReach(robot, ds.leg(s), s, stepping.min_knee_bend);
  const int pelvis_frame = robot.taskFrame("pelvis");
  const Pose X_B_pelvis_inv = pelvis_frame >= 0 ? m.frames[pelvis_frame].placement.inverse() : Pose();
  Cclik ik(robot, options);
  ik.reset(q0);
  const std::vector<int>& ub = ik.upperBodyJoints();
  const int nu = static_cast<int>(ub.size());
  JointTrajectory out;
  out.robot = robot.config.name;
  out.source = motion.source;
  out.rate = options.rate;
  out.lead_in = lead;
  out.status.resize(N);
  out.torso_target.resize(N);
  std::vector<VecX> y(N, VecX(6 + nu));
  LandmarkFrame frame;
  const TorsoLimits& lim = options.torso;
  for (int k = 0; k < N; ++k) {
    interp.at(k * dt, frame);
    Pose X_T = basePose(q0);
    const size_t P = static_cast<size_t>(Landmark::Pelvis);
    if (frame.valid[P] && pelvis_frame >= 0) X_T = Pose(frame.R[P], frame.p[P]) * X_B_pelvis_inv;
    out.torso_target[k] = X_T;
    Vec3 ypr = zyxAngles(X_T.R);
    ypr(1) = softClamp(ypr(1), -lim.max_tilt, lim.max_tilt, lim.angle_softness);
    ypr(2) = softClamp(ypr(2), -lim.max_tilt, lim.max_tilt, lim.angle_softness);
    const Mat3 R = zyxRotation(ypr);
    Vec3 c[2];
    for (int s = 0; s < 2; ++s) c[s] = sched.sole[s][k].act(reach[s].ankle_S) - R * reach[s].hip_B;
    const Vec3 p = projectTwoBalls(X_T.p, c[0], reach[0].reach, c[1], reach[1].reach);
    const double moved = (p - X_T.p).norm();
    if (moved > 1e-6) {
      ++sched.lowered;
      sched.max_lowering = std::max(sched.max_lowering, moved);
    }
    y[k].head<3>() = p;
    if (k > 0) ypr(0) = y[k - 1](3) + wrapPi(ypr(0) - y[k - 1](3));
    y[k].segment<3>(3) = ypr;
    const VecX& qk = k == 0 ? q0 : ik.step(frame);
    if (k > 0) out.status[k] = ik.status();
    for (int c2 = 0; c2 < nu; ++c2) y[k](6 + c2) = qk(m.jointQ(ub[c2]));
    if (progress) progress(k, N);
  }
  if (N > 1) out.status[0] = out.status[1];
  {  // The first 0.1 s blended from the start posture exactly: the trajectory starts at rest.
    VecX yst(6 + nu);
    const Pose X0 = basePose(q0);
    yst.head<3>() = X0.p;
    yst.segment<3>(3) = zyxAngles(X0.R);
    for (int c2 = 0; c2 < nu; ++c2) yst(6 + c2) = q0(m.jointQ(ub[c2]));
    const double ts = std::min(0.1, 0.3 * lead);
    for (int k = 0; k < N && k * dt < ts; ++k) {
      const double x = k * dt / ts, sg = x * x * x * (10 - 15 * x + 6 * x * x);
      VecX start = yst;
      start(3) = y[k](3) + wrapPi(yst(3) - y[k](3));
      y[k] = start + sg * (y[k] - start);
    }
  }

  // 5. Legs from the smoothed base and this sample's sole targets.
  Data data(m);
  out.q = Table(m.nq);
  out.v = Table(m.nv);
  out.a = Table(m.nv);
  out.q.resizeRows(N);
  out.v.resizeRows(N);
  out.a.resizeRows(N);
  VecX ysk, ydk, yddk, q_prev = q0;
  const int hand_frame[2] = {robot.taskFrame("r_hand"), robot.taskFrame("l_hand")};
  const size_t hand_lm[2] = {static_cast<size_t>(Landmark::RHand), static_cast<size_t>(Landmark::LHand)};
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
    q = q_prev;
    for (int c2 = 0; c2 < nu; ++c2) q(m.jointQ(ub[c2])) = ysk(6 + c2);
    ds.setSoles(sched.sole[0][k], sched.sole[1][k]);
    const VecX q_start = q;  // the warm start (the last sample's legs)
    DoubleSupportResult r = ds.solve(X, q);
    // Where smoothing carried the base past the legs' reach: lowered until they reach (the rates stay
    // the smoothed ones; counted), each try from the same warm start; none reaching: the first kept.
    if (!r.feet_exact) {
      const VecX q_first = q;
      const DoubleSupportResult r_first = r;
      bool reached = false;
      for (double drop = 0.002; drop <= 0.1 + 1e-12; drop += 0.002) {
        Pose Xl = X;
        Xl.p.z() -= drop;
        q = q_start;
        r = ds.solve(Xl, q);
        if (r.feet_exact) {
          ++sched.lowered;
          sched.max_lowering = std::max(sched.max_lowering, drop);
          reached = true;
          break;
        }
      }
      if (!reached) {
        q = q_first;
        r = r_first;
      }
    }
    if (r.foot_position_error > 1e-3) ++sched.unreachable;
    for (int s = 0; s < 2; ++s)
      if (sched.stance[s][k]) sched.max_stance_error = std::max(sched.max_stance_error, r.foot_position_error);
    const Pose Xq = basePose(q);
    Vec6 vB, aB;
    vB.head<3>() = Xq.R.transpose() * w;
    vB.tail<3>() = Xq.R.transpose() * ydk.head<3>();
    aB.head<3>() = Xq.R.transpose() * wd;
    aB.tail<3>() = Xq.R.transpose() * yddk.head<3>() - vB.head<3>().cross(vB.tail<3>());
    Eigen::Map<VecX> v = out.v[k], a = out.a[k];
    v.setZero();
    a.setZero();
    for (int c2 = 0; c2 < nu; ++c2) {
      v(m.jointV(ub[c2])) = ydk(6 + c2);
      a(m.jointV(ub[c2])) = yddk(6 + c2);
    }
    const Vec6 tw[2] = {sched.sole_velocity[0][k], sched.sole_velocity[1][k]};
    const Vec6 ac[2] = {sched.sole_acceleration[0][k], sched.sole_acceleration[1][k]};
    ds.velocities(q, vB, tw, v);
    ds.accelerations(q, v, aB, ac, a, data);
    IkFrameStatus& st = out.status[k];
    st.foot_position_error = r.foot_position_error;
    st.foot_rotation_error = r.foot_rotation_error;
    st.legs_unreachable = r.foot_position_error > 1e-3;
    st.min_capsule_distance = ik.capsuleClearance(q, nullptr, &st.min_capsule_pair);
    interp.at(k * dt, frame);  // hand errors against the smoothed landmarks, as solve_ik's
    forwardKinematics(m, data, q);
    const Pose X_ref = options.tasks_relative_to_pelvis ? out.torso_target[k] : Xq;
    for (int h = 0; h < 2; ++h) {
      st.hand_error[h] = st.hand_error_local[h] = -1;
      if (hand_frame[h] < 0 || !frame.valid[hand_lm[h]]) continue;
      const Vec3 ph = framePlacement(m, data, hand_frame[h]).p;
      st.hand_error[h] = (ph - frame.p[hand_lm[h]]).norm();
      st.hand_error_local[h] = (Xq.inverse().act(ph) - X_ref.inverse().act(frame.p[hand_lm[h]])).norm();
    }
    q_prev = q;
  }
  if (progress) progress(N, N);
  return out;
}

}  // namespace mrac::ik
