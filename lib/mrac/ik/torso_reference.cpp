#include "mrac/ik/torso_reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mrac/configuration.hpp"

namespace mrac::ik {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
inline double softplus(double u) { return u > 0 ? u + std::log1p(std::exp(-u)) : std::log1p(std::exp(u)); }
}  // namespace

double softMin(double a, double b, double w) {
  if (!std::isfinite(b)) return b > 0 ? a : b;
  return a - w * softplus((a - b) / w);
}
double softMax(double a, double b, double w) { return -softMin(-a, -b, w); }
double softClamp(double x, double lo, double hi, double w) {
  if (lo > hi) return 0.5 * (lo + hi);
  return std::min(hi, std::max(lo, softMax(softMin(x, hi, w), lo, w)));
}

Vec3 zyxAngles(const Mat3& R) {
  const double theta = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
  return Vec3(std::atan2(R(1, 0), R(0, 0)), theta, std::atan2(R(2, 1), R(2, 2)));
}
Mat3 zyxRotation(const Vec3& ypr) {
  return (Eigen::AngleAxisd(ypr(0), Vec3::UnitZ()) * Eigen::AngleAxisd(ypr(1), Vec3::UnitY()) *
          Eigen::AngleAxisd(ypr(2), Vec3::UnitX()))
      .toRotationMatrix();
}

TorsoReference::TorsoReference(DoubleSupport& legs, const TorsoLimits& limits)
    : legs_(legs), limits_(limits), q_at_(legs.robot().standing_q), q_work_(legs.robot().standing_q),
      v_eval_(VecX::Zero(legs.robot().model.nv)) {
  updateFeetFrame();
}

void TorsoReference::updateFeetFrame() {
  const Pose& a = legs_.sole(0);
  const Pose& b = legs_.sole(1);
  const double yaw_a = std::atan2(a.R(1, 0), a.R(0, 0)), yaw_b = std::atan2(b.R(1, 0), b.R(0, 0));
  double dy = yaw_b - yaw_a;
  dy = std::atan2(std::sin(dy), std::cos(dy));
  X_WF_.R = Eigen::AngleAxisd(yaw_a + 0.5 * dy, Vec3::UnitZ()).toRotationMatrix();
  X_WF_.p = 0.5 * (a.p + b.p);
  yaw_prev_ = 0;
}

Pose TorsoReference::poseAt(const Mat3& R, double dx, double dy, double z) const {
  return Pose(R, X_WF_.p + X_WF_.R * Vec3(dx, dy, z));
}

double TorsoReference::slack(const Eigen::Ref<const VecX>& q) const {
  double s = kInf;
  for (int side = 0; side < 2; ++side) {
    const LegChain& leg = legs_.leg(side);
    for (int k = 0; k < leg.dof(); ++k) {
      const double qk = q(leg.q_index[k]);
      s = std::min({s, qk - leg.lower[k] - limits_.leg_limit_margin, leg.upper[k] - qk - limits_.leg_limit_margin});
      if (k == leg.knee) s = std::min(s, leg.knee_sign * qk - limits_.knee_margin);
    }
  }
  return s;
}

TorsoReference::Eval TorsoReference::evaluate(const Mat3& R, double dx, double dy, double z, Eigen::Ref<VecX> q) {
  Eval e;
  e.z = z;
  const DoubleSupportResult r = legs_.solve(poseAt(R, dx, dy, z), q);
  e.ok = r.feet_exact;
  if (!e.ok) return e;
  // Leg rates for a unit upward base velocity (body coordinates).
  Vec6 vB = Vec6::Zero();
  vB.tail<3>() = basePose(q).R.transpose() * (X_WF_.R * Vec3::UnitZ());
  legs_.velocities(q, vB, v_eval_);
  // For 5-DoF legs the base cannot always move straight up: scale by the height rate it achieves.
  const double zrate = (basePose(q).R * v_eval_.segment<3>(3)).dot(X_WF_.R * Vec3::UnitZ());
  const double scale = std::abs(zrate) > 1e-6 ? 1.0 / zrate : 0.0;
  e.up = e.down = kInf;
  e.reach_up = e.reach_down = kInf;
  e.slack = kInf;
  auto consider = [&](double c, double dc) {
    e.slack = std::min(e.slack, c);
    if (dc < -1e-9) {
      if (c < e.up) e.up = c, e.dup = dc;
      e.reach_up = std::min(e.reach_up, c / -dc);
    } else if (dc > 1e-9) {
      if (c < e.down) e.down = c, e.ddown = dc;
      e.reach_down = std::min(e.reach_down, c / dc);
    }
  };
  for (int side = 0; side < 2; ++side) {
    const LegChain& leg = legs_.leg(side);
    for (int k = 0; k < leg.dof(); ++k) {
      const double qk = q(leg.q_index[k]), dq = v_eval_(leg.v_index[k]) * scale;
      consider(qk - leg.lower[k] - limits_.leg_limit_margin, dq);
      consider(leg.upper[k] - qk - limits_.leg_limit_margin, -dq);
      if (k == leg.knee) consider(leg.knee_sign * qk - limits_.knee_margin, leg.knee_sign * dq);
    }
  }
  return e;
}

// The bound in direction dir (+1 up, −1 down) from the evaluation `start` (made at q_at_): root of
// the binding constraint, bracketed between a feasible and an infeasible height.
double TorsoReference::findBound(const Mat3& R, double dx, double dy, const Eval& start, int dir) {
  Eval e = start;
  const double c0 = dir > 0 ? e.up : e.down;
  if (!std::isfinite(c0)) return kInf * dir;
  double z_in = c0 >= 0 ? e.z : -dir * kInf;  // feasible side
  double z_out = c0 >= 0 ? dir * kInf : e.z;  // infeasible side
  q_work_ = q_at_;
  for (int it = 0; it < 12; ++it) {
    const double c = dir > 0 ? e.up : e.down;
    const double dc = dir > 0 ? e.dup : e.ddown;
    if (e.ok && std::isfinite(c) && std::abs(c) < 1e-6) return e.z;
    double z_next = std::numeric_limits<double>::quiet_NaN();
    if (e.ok && std::isfinite(c) && dc != 0.0) z_next = e.z - c / dc;  // Newton
    const double lo = std::min(z_in, z_out), hi = std::max(z_in, z_out);
    if (!(z_next > lo && z_next < hi)) {
      if (std::isfinite(z_in) && std::isfinite(z_out))
        z_next = 0.5 * (z_in + z_out);
      else if (std::isfinite(z_in))
        z_next = z_in + dir * 0.01;
      else
        z_next = z_out - dir * 0.01;
    }
    const Eval n = evaluate(R, dx, dy, z_next, q_work_);
    if (!n.ok) {
      z_out = z_next;
      q_work_ = q_at_;
      e.ok = false;
      continue;
    }
    const double cn = dir > 0 ? n.up : n.down;
    if (!std::isfinite(cn) || cn >= 0)
      z_in = z_next;
    else
      z_out = z_next;
    e = n;
    if (std::isfinite(z_in) && std::isfinite(z_out) && std::abs(z_out - z_in) < 1e-7) break;
  }
  return std::isfinite(z_in) ? z_in : z_out;
}

TorsoClampResult TorsoReference::clamp(const Pose& X_target, Eigen::Ref<VecX> q) {
  TorsoClampResult res;
  const TorsoLimits& L = limits_;
  // Orientation.
  Vec3 ypr = zyxAngles(X_WF_.R.transpose() * X_target.R);
  const double dyaw = ypr(0) - yaw_prev_;
  ypr(0) = yaw_prev_ + std::atan2(std::sin(dyaw), std::cos(dyaw));
  yaw_prev_ = ypr(0);
  const Vec3 ypr_c(softClamp(ypr(0), -L.max_yaw, L.max_yaw, L.angle_softness),
                   softClamp(ypr(1), -L.max_tilt, L.max_tilt, L.angle_softness),
                   softClamp(ypr(2), -L.max_tilt, L.max_tilt, L.angle_softness));
  res.orientation_limited = (ypr_c - ypr).cwiseAbs().maxCoeff() > 1e-3 * L.angle_softness;
  const Mat3 R = X_WF_.R * zyxRotation(ypr_c);
  // Horizontal position.
  const Vec3 d = X_WF_.R.transpose() * (X_target.p - X_WF_.p);
  const double dx = softClamp(d.x(), -L.max_forward, L.max_forward, L.position_softness);
  const double dy = softClamp(d.y(), -L.max_lateral, L.max_lateral, L.position_softness);
  res.position_limited = std::max(std::abs(dx - d.x()), std::abs(dy - d.y())) > 1e-3 * L.position_softness;

  // Height bounds.
  const double w = L.height_softness;
  q_at_ = q;
  Eval at = evaluate(R, dx, dy, d.z(), q_at_);
  if (!at.ok) {
    // Out of reach at the target height: start from the current height, which was feasible.
    const double z0 = (X_WF_.R.transpose() * (basePose(q).p - X_WF_.p)).z();
    q_at_ = q;
    at = evaluate(R, dx, dy, z0, q_at_);
  }
  double z_hi = kInf, z_lo = -kInf;
  if (at.ok) {
    z_hi = at.z + at.reach_up;
    z_lo = at.z - at.reach_down;
    if (at.up < 0 || at.reach_up < 10 * w || d.z() > at.z) z_hi = findBound(R, dx, dy, at, +1);
    if (at.down < 0 || at.reach_down < 10 * w || d.z() < at.z) z_lo = findBound(R, dx, dy, at, -1);
  }
  res.z_hi = z_hi;
  res.z_lo = z_lo;
  double z = d.z();
  if (std::isfinite(z_hi) || std::isfinite(z_lo)) {
    if (z_lo > z_hi - 4 * w)
      z = 0.5 * (z_lo + z_hi);
    else
      z = softClamp(d.z(), z_lo, z_hi, w);
  }
  res.height_limited = std::abs(z - d.z()) > 1e-3 * w;
  res.X = poseAt(R, dx, dy, z);
  res.legs = legs_.solve(res.X, q);
  res.X = basePose(q);  // legs with fewer DoF move the base to the nearest reachable pose
  res.slack = slack(q);
  return res;
}

}  // namespace mrac::ik
