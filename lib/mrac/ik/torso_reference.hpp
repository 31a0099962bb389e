// The torso (base link) reference: the pelvis landmark pose made reachable by the legs.
//
// Feet frame F: origin midway between the two fixed soles, z up, x along the soles' mean heading.
// Target X_T → clamped X_C, each limit soft (C∞, never beyond the limit, within 1e-4·w of the input
// well inside it):
//   orientation  R_Fᵀ R_T = Rz(ψ) Ry(θ) Rx(φ):  ψ ∈ ±max_yaw, θ, φ ∈ ±max_tilt   (softness w_ang);
//                ψ is unwrapped from call to call (the branch nearest the previous target's), so a
//                subject turning through ±π keeps the base at the same yaw limit instead of flipping
//                it to the other one
//   position     d = R_Fᵀ (p_T − p_F):           d_x ∈ ±max_forward, d_y ∈ ±max_lateral (softness w)
//   height       d_z ∈ [z_lo, z_hi]                                                (softness w_z)
// The height bounds are where the legs stop being feasible at the clamped (ψ, θ, φ, d_x, d_y):
//   c_i(z) ≥ 0 for every leg joint i:  q_i − lower_i − m ≥ 0,  upper_i − q_i − m ≥ 0,  and for the knee
//   s_k q_knee − knee_margin ≥ 0 (s_k = the knee's bending sign: knees never straighter than the margin)
// c_i(z) is evaluated by double-support IK, dc_i/dz from the leg rates at a unit vertical base velocity;
// the bound is the root of min_i c_i (over the constraints tightening in that direction), found by a
// safeguarded Newton iteration (bracketed, bisection fallback) only when a linear estimate puts it
// within 10 w_z of the target; farther bounds are the linear estimate (their effect is < 1e-4 w_z).
//   smin(a, b) = a − w·softplus((a − b)/w),  smax(a, b) = −smin(−a, −b).
#pragma once

#include "mrac/ik/double_support.hpp"

namespace mrac::ik {

struct TorsoLimits {
  double max_tilt = 0.35;  // rad: roll and pitch of the base relative to the feet frame
  double max_yaw = 0.6;  // rad: yaw of the base relative to the feet frame
  double max_forward = 0.12;  // m: base origin ahead of / behind the feet centre
  double max_lateral = 0.10;  // m: base origin to either side of the feet centre
  double knee_margin = 0.15;  // rad: knees never straighter than this
  double leg_limit_margin = 0.02;  // rad: leg joints kept this far inside their URDF limits
  double position_softness = 0.01;  // m: w
  double height_softness = 0.001;  // m: w_z (the height saturates within a few mm of full reach)
  double angle_softness = 0.03;  // rad: w_ang
};

struct TorsoClampResult {
  Pose X;  // the clamped base pose (what the legs carry)
  bool orientation_limited = false, position_limited = false, height_limited = false;
  double z_lo = 0, z_hi = 0;  // height bounds in the feet frame (m)
  double slack = 0;  // min_i c_i at X (rad)
  DoubleSupportResult legs;  // the double-support solve at X
};

/// Smooth saturations (softness w > 0).
double softMin(double a, double b, double w);
double softMax(double a, double b, double w);
double softClamp(double x, double lo, double hi, double w);

/// Z-Y-X angles (ψ, θ, φ) with R = Rz(ψ) Ry(θ) Rx(φ), θ ∈ [−π/2, π/2]; and back.
Vec3 zyxAngles(const Mat3& R);
Mat3 zyxRotation(const Vec3& ypr);

class TorsoReference {
 public:
  TorsoReference(DoubleSupport& legs, const TorsoLimits& limits);

  /// Recomputes the feet frame from the DoubleSupport's soles (after DoubleSupport::setFeet); forgets
  /// the target's yaw history.
  void updateFeetFrame();
  const Pose& feetFrame() const { return X_WF_; }
  const TorsoLimits& limits() const { return limits_; }

  /// Clamps X_target and solves the legs there. q: the current configuration (a feasible base pose
  /// and legs, used as the warm start); on return its base and legs are those of the result.
  TorsoClampResult clamp(const Pose& X_target, Eigen::Ref<VecX> q);

  /// min_i c_i at q (rad): negative when a leg joint is within its margin of a limit.
  double slack(const Eigen::Ref<const VecX>& q) const;

 private:
  struct Eval {
    bool ok = false;
    double z = 0;
    double up = 0, down = 0;  // min c_i over constraints tightening upwards (c' < 0) / downwards (c' > 0)
    double dup = 0, ddown = 0;  // their derivatives dc/dz
    double reach_up = 0, reach_down = 0;  // linear estimates of the distance to the bounds (m, ≥ 0 when feasible)
    double slack = 0;  // min over all c_i
  };
  Eval evaluate(const Mat3& R, double dx, double dy, double z, Eigen::Ref<VecX> q);
  double findBound(const Mat3& R, double dx, double dy, const Eval& start, int dir);
  Pose poseAt(const Mat3& R, double dx, double dy, double z) const;

  DoubleSupport& legs_;
  TorsoLimits limits_;
  Pose X_WF_;
  double yaw_prev_ = 0;  // the last target yaw, unwrapped (a subject turning past ±π stays at the same limit)
  VecX q_at_, q_work_, v_eval_;  // scratch configurations and rates (sized once)
};

}  // namespace mrac::ik
