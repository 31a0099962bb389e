// Constrained closed-loop inverse kinematics (CCLIK, after Dariush et al.): landmark targets → the
// whole robot's configuration, one control step at a time, feet fixed in double support.
//
// Per step k → k+1 (Δt = 1 / rate), given the landmarks at t_{k+1}:
//  1. Torso: X_T = pelvis landmark pose (as the pose of the base link); torso_reference soft-limits it
//     to X_C (tilt, yaw, horizontal offset, height within the legs' reach with bent knees).
//     The base follows X_C with bounded acceleration (world linear A, angular A_ω, per component):
//       v_des = v_C + clamp(K_t e, ±√(2 A |e|)),  v ← v + clamp(v_des − v, ±A Δt),
//     e the pose error to X_C, v_C the rate of X_C; A is lowered so that no leg joint accelerates
//     beyond ā (q̇_legs = L v_B, L from double_support), the change of the base twist is scaled
//     likewise, and vertically v_z ≤ √(2 A (z_hi − z)), v_z ≥ −√(2 A (z − z_lo)) brakes before
//     the legs' reach. Capsule pairs moved by the legs alone (thigh–thigh, foot–foot) get the
//     arms' braking damper (below) on the base twist δ_B (6), legs following (q̇_legs = L δ_B):
//       min ½ ‖δ_B − log₆(X_k⁻¹ X_F)‖²_W  s.t.  G_p L δ_B ≥ −b_c(d_p − d_p,floor),
//     d_p,floor = min(margin + 3 mm, the pair's clearance at reset), and the knee and leg-limit
//     margins c_i = s_i q_j − o_i within 0.15 rad get s_i L_j δ_B ≥ −b_ā(c_i). double_support solves the
//     legs at X_k exp(δ_B); the step is scaled (s ∈ (0, 1], X_k exp(s δ_B)) until every leg joint
//     moves less than κ v̄_i Δt, the legs reach, leg-only pairs keep their floors and the knee /
//     leg-limit margins hold (to 0.5 mrad; once lost, they get no worse); else the base is held.
//  2. Upper body, in base coordinates (the base carries the torso motion; the arms follow):
//     targets x_d = X_ref⁻¹ · landmark, X_ref = the pelvis landmark pose (or the robot's base);
//     tasks: hands (position, orientation), elbows, shoulders (position), head, chest (position,
//     orientation); first iteration of a step:
//       e_i = [x_d,i(k+1) − x_d,i(k)] + sat(α (x_d,i(k) − x_i(q_k))),   α = min(1, K Δt)
//     (feed-forward of the target motion plus proportional feedback of the tracking error, the
//     feedback saturated at v_fb Δt / ω_fb Δt so that unreachable targets are approached calmly);
//     rotation errors log₃(R_d Rᵀ).
//     Variables:   δq (n_u, the joints that are not leg joints)
//     Objective:   min Σ_i w_i ‖J_i δq − e_i‖² + w_p ‖δq − β (q_rest − q)‖² + λ² ‖δq‖²     (β = Δt · 1 s⁻¹)
//     Constraints: max(−κ v̄ Δt, δq_{k−1} − ā Δt², −b_ā(d_lo − ρ_s), −ζ Δt (d_lo − ρ_s), −d_lo)
//                  ≤ δq ≤ (mirror)   (velocity limits; acceleration bound ā; joint limits by a
//                  braking damper, d_lo = q − lower: a joint approaching a limit brakes within ā and
//                  then slows down exponentially with rate ζ, never passes it; the acceleration
//                  bound gives way where it conflicts with the others, flagged)
//                  n_abᵀ (J_a(c_a) − J_b(c_b)) δq ≥ −b_c(d_ab − d_s)   for every capsule pair
//                  closer than d_i (self-collision damper; d_s = the margin + 3 mm), with the
//                  discrete braking step b(d) = a (√(1/4 + 2d/a) − 1/2), a = A_c Δt² (steps that
//                  shrink by a each stop exactly at d_s: deceleration A_c); joints brake towards
//                  their limits the same way with a = ā Δt²
//     solved exactly by qp_active_set (J_a: point Jacobian of the closest point c_a on capsule a);
//     if infeasible: without the acceleration bound, then collision rows relaxed to "no approach",
//     then without them (each recorded in the status).
//     max_iters > 1 re-linearises within the step (Gauss–Newton, same step budget).
//  3. q_{k+1} = [X_{k+1}, legs, q_u + δq]. Status recorded per step.
// Sizes: n_u ≤ nj, task rows ≤ 6 · 8, collision rows ≤ capsule pairs. No allocation per step.
#pragma once

#include <array>
#include <limits>
#include <vector>

#include "mrac/data.hpp"
#include "mrac/ik/double_support.hpp"
#include "mrac/ik/qp_active_set.hpp"
#include "mrac/ik/torso_reference.hpp"
#include "mrac/mocap/landmarks.hpp"

namespace mrac::ik {

struct TaskWeight {
  double position = 0;  // 1/m²
  double orientation = 0;  // 1/rad²
};

struct IkOptions {
  double rate = 200;  // control rate (Hz)

  // Tasks (weights of the least squares; 0 disables a term).
  TaskWeight hand{1.0, 0.02};
  TaskWeight elbow{0.1, 0};
  TaskWeight shoulder{0.02, 0};
  TaskWeight head{0.01, 0.02};
  TaskWeight chest{0.01, 0.05};
  double posture_weight = 1e-4;  // w_p: pull towards the standing posture (1/rad²)
  double damping = 1e-2;  // λ
  double gain = 40;  // K (1/s): feedback of the tracking error
  double max_feedback_speed = 0.5;  // v_fb (m/s): the feedback's task speed is saturated here
  double max_feedback_rate = 2.0;  // ω_fb (rad/s)
  int max_iters = 1;  // Gauss–Newton iterations per control step
  bool tasks_relative_to_pelvis = true;  // X_ref = pelvis landmark (true) or the robot's base (false)

  // Joint limits.
  double velocity_scale = 0.95;  // κ: fraction of the URDF velocity limits used
  double max_acceleration = 80.0;  // ā (rad/s² or m/s²): joint acceleration bound of the raw steps
  double limit_gain = 10.0;  // ζ (1/s): joints approach their position limits no faster than ζ·distance
                             // (decelerating at ā at most when faster; the braking curve keeps them short)
  double limit_security = 0.0;  // ρ_s (rad or m): and stop this far from them

  // Self-collision.
  bool collision_avoidance = true;
  double collision_margin = 0.02;  // (m): minimum clearance of checked capsule pairs
  double collision_influence = 0.1;  // d_i (m): pairs closer than this are constrained
  double collision_deceleration = 20.0;  // A_c (m/s²): capsules approaching each other brake at most this hard

  // Torso and legs (knee margin, tilt, reach).
  TorsoLimits torso;
  double torso_gain = 20;  // K_t (1/s): the base's pursuit of its clamped target
  double torso_max_acceleration = 3;  // A (m/s²): 3 m/s² moves the ZMP by ≈ 20 cm
  double torso_max_angular_acceleration = 10;  // A_ω (rad/s²)
  // Balance task (upper-body mode, where the torso's horizontal place is the IK's to choose): the
  // torso target is shifted horizontally by δ, an integral of the CoM projection's error to its place
  // at reset (the standing posture's):  δ ← δ + K_c Δt (c_0 − c(q_k))_xy, clamped to the torso's
  // position limits (max_forward, max_lateral in the feet frame). The arm, chest and head targets move
  // with the torso (they are relative to it). 0 = off: the pelvis landmark alone places the torso.
  double com_gain = 0;  // K_c (1/s)

  // Batch solveIk only: resampling and smoothing.
  double lead_in = 1.0;  // s: minimum-jerk blend from the standing posture (at rest) ...
  double lead_in_ramp = 0.3;  // s: ... then a ramp entering frame 0 at the clip's own velocity
                              // (frame 0 is at t = lead_in + lead_in_ramp)
  double lead_out = 0.3;  // s: after the last frame the motion decays to rest
  bool return_to_standing = true;  // then back to the standing posture (minimum jerk, landmarks at
  double return_speed = 0.4;  //   most return_speed m/s and return_angular_speed rad/s, 1–4 s)
  double return_angular_speed = 0.8;
  double hold = 0.5;  // s: at the end, at rest, the last part blended exactly to standing
  double landmark_smoothing = 0.04;  // s: σ of the Gaussian pre-filter of the landmarks (batch; 0 = none)
  double smoothing_width = 0.02;  // s: knot spacing h of the B-spline smoothing kernel (0 = none)
  int smoothing_degree = 3;

  double converged_tolerance = 0.01;  // m: hands within this of their targets (base coordinates)

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

struct IkFrameStatus {
  bool converged = false;  // every valid hand within converged_tolerance (base coordinates)
  double task_error = 0;  // m: RMS position error over the active position tasks (base coordinates)
  double orientation_error = 0;  // rad: max over the active orientation tasks
  double hand_error[2] = {0, 0};  // m: |hand frame − hand landmark| in world (right, left); −1 if no target
  double hand_error_local[2] = {0, 0};  // m: the same in base coordinates (what the IK controls)
  int limits_active = 0;  // upper-body joints held by their position-limit damper
  int velocity_limited = 0;  // upper-body joints at their velocity bound
  int collision_active = 0;  // collision constraints active in the QP
  double min_capsule_distance =
      std::numeric_limits<double>::infinity();  // m, over all checked pairs
                                                // (streaming: exact below collision_influence, else a lower bound)
  int min_capsule_pair = -1;  // robot.capsule_pairs index of that minimum (set by solveIk's re-evaluation; −1: none)
  bool qp_ok = true;  // the QP was solved (else: collision rows dropped, see qp_fallback)
  bool qp_fallback = false;  // collision rows relaxed or dropped
  bool acceleration_relaxed = false;  // the acceleration bound gave way to safety
  bool torso_orientation_limited = false, torso_position_limited = false, torso_height_limited = false;
  bool torso_rate_limited = false;  // the base step was shortened for the legs' velocity limits
  bool torso_clearance_limited = false;  // ... or to keep leg–leg capsule pairs apart
  bool legs_unreachable = false;  // the legs could not carry the clamped torso (base held back)
  bool torso_held = false;  // no admissible base step was found: the base kept its pose
  double foot_position_error = 0;  // m (max over the soles)
  double foot_rotation_error = 0;  // rad
};

/// Streaming CCLIK: reset(), then step() once per control step. One instance per thread.
class Cclik {
 public:
  Cclik(const Robot& robot, const IkOptions& options);
  Cclik(const Cclik&) = delete;  // the torso reference points into this object's double support
  Cclik& operator=(const Cclik&) = delete;

  /// Starts at q0 (nq); the feet stay where q0 puts them.
  void reset(const Eigen::Ref<const VecX>& q0);
  /// Advances one control step towards the landmarks of the next instant; returns q_{k+1}.
  const VecX& step(const LandmarkFrame& targets);

  const VecX& q() const { return q_; }
  const IkFrameStatus& status() const { return status_; }
  /// The base pose the pelvis landmark asked for in the last step (before limits).
  const Pose& torsoTarget() const { return X_T_; }
  /// The balance task's horizontal torso shift δ (world, m; zero when com_gain = 0).
  const Vec3& comShift() const { return com_shift_; }
  const IkOptions& options() const { return opt_; }
  const DoubleSupport& doubleSupport() const { return ds_; }
  const std::vector<int>& upperBodyJoints() const { return ub_joints_; }
  /// The QP variable of each body's joint (−1: a leg joint or the base).
  const std::vector<int>& columnOfBody() const { return col_of_body_; }

  /// Clearances of all checked capsule pairs at q (m): the minimum, and writes per-pair values
  /// when `per_pair` is not null (size capsule_pairs), and the index in robot.capsule_pairs of the
  /// minimum in `which` when not null (−1 without pairs). Uses the internal Data (allocates only
  /// when per_pair must grow).
  double capsuleClearance(const Eigen::Ref<const VecX>& q, std::vector<double>* per_pair = nullptr,
                          int* which = nullptr);

 private:
  struct Task {
    int landmark = 0;
    int body = 0;
    Pose placement;  // X_BF in the body
    double w_pos = 0, w_rot = 0;
  };
  void torsoStep();
  void upperBodyStep(const LandmarkFrame& f);
  int buildCollisionRows();
  // Broad phase: each capsule inside a sphere; sphere distances bound the clearance from below.
  void updateCapsuleSpheres();  // sphere centres at data_.oMi
  double sphereBound(int pair) const;  // ≤ the pair's clearance
  std::vector<Vec3> sphere_local_, sphere_center_;
  std::vector<double> sphere_radius_;
  double collisionBrake(double distance) const;  // allowed approach per step at this distance above d_s
  void taskErrors(bool first_iteration);

  const Robot& robot_;
  IkOptions opt_;
  double dt_;
  Data data_;
  DoubleSupport ds_;
  TorsoReference torso_;
  std::vector<int> ub_joints_;  // actuated-joint indices of the upper body (QP variables)
  std::vector<int> col_of_body_;  // QP column of each body's joint, −1 for legs and the base
  std::vector<Task> tasks_;
  Pose X_B_pelvis_inv_;  // (placement of the pelvis task frame in the base)⁻¹
  std::vector<char> locked_;  // per upper-body column: held at the standing posture (robot.ik_locked)
  VecX q_rest_;  // standing posture of the upper-body joints (n_u)
  std::vector<double> lower_, upper_, vmax_;  // per QP column

  VecX q_, q_prev_, q_local_;  // q_local_: base at the identity (base coordinates)
  Pose X_T_;
  Data data_com_;  // the balance task's CoM (world coordinates)
  Vec3 com_target_ = Vec3::Zero(), com_shift_ = Vec3::Zero();
  bool has_targets_ = false;
  Vec3 torso_v_ = Vec3::Zero(), torso_w_ = Vec3::Zero();  // the base's rate (world)
  Pose X_C_prev_;  // last clamped target
  // The base pose of the acceleration-bounded follower for this step.
  Pose torsoFollow(const TorsoClampResult& c);
  std::vector<Vec3> pd_, pd_prev_;  // targets per task, base coordinates (this and the last step)
  std::vector<Mat3> Rd_, Rd_prev_;
  std::vector<char> tvalid_, tvalid_prev_;
  std::vector<Vec3> carry_p_, carry_r_;  // (1 − α) × last tracking error

  int n_u_ = 0;
  MatX Jt_;
  VecX et_;  // weighted task rows
  MatX H_;
  VecX g_, lb_, ub_, dq_, dq_total_, dq_last_, box_lo_, box_hi_, acc_lo_, acc_hi_;
  MatX C_;
  VecX d_;  // collision rows
  std::vector<int> row_pair_;
  std::vector<int> lower_pairs_;  // capsule pairs no upper-body joint moves (legs and base only)
  std::vector<double> lower_floor_;  // their clearance floors: min(margin, clearance at reset)
  double lowerClearanceSlack(const Eigen::Ref<const VecX>& q);  // min over lower pairs of d − floor
  // The base twist towards X_C, projected so that the lower pairs keep their floors and the legs
  // their knee / limit margins (a QP in 6 variables; returns whether it changed the twist).
  bool torsoClearanceStep(const Pose& X_C, Vec6& delta);
  std::vector<int> leg_col_of_body_;  // index of each leg body's joint in [right leg, left leg]
  MatX L_;  // leg rates per unit base twist
  VecX leg_rates_;  // scratch: L_ times a twist
  MatX Cb_;
  VecX db_;  // rows of the base-twist damper
  Eigen::RowVectorXd Gl_;  // one pair's gradient in the leg joints
  BoxInequalityQp qp_base_;
  VecX base_lo_, base_hi_;  // the base QP has no bounds (±∞)
  BoxInequalityQp qp_;
  IkFrameStatus status_;
};

}  // namespace mrac::ik
