// Double support: both soles fixed at their initial poses; the legs follow the base (torso) pose.
//
// Square legs (6 DoF each): the base takes its target exactly and each leg is solved by leg_ik
// (exact to rounding). Legs with fewer DoF (Unitree H1: 5) cannot carry an arbitrary base pose, so
// the base pose becomes the weighted least-squares compromise under the hard foot constraints.
//
// Linearised, per foot k (base body twist x_B = [δω; δv], sole error b_k in base coordinates):
//   B_k x_B + J_k δq_k = b_k,   B_k = [I 0; −S(r_k) I]
//   (r_k: sole origin in base coordinates, J_k (6 x n_k): leg Jacobian in base coordinates,
//   b_k = [R_Bᵀ e_rot,k; R_Bᵀ e_pos,k] with e_k the sole's pose error in world coordinates).
// Solvable in δq_k iff N_kᵀ (b_k − B_k x_B) = 0, N_k (6 x (6 − n_k)) an orthonormal basis of the
// left null space of J_k (from its QR factorisation). Stacked: M x_B = c, M = [N_kᵀ B_k], c = [N_kᵀ b_k].
//   Variables:   x_B (6)
//   Objective:   min ½ (x_B − e_B)ᵀ W (x_B − e_B),  W = diag(w_rot I₃, I₃)
//                e_B = [log₃(R_Bᵀ R_T); R_Bᵀ (p_T − p_B)] (the base's error towards its target)
//   Constraints: M x_B = c
//   Solution:    x_B = e_B − W⁻¹Mᵀ (M W⁻¹ Mᵀ)⁻¹ (M e_B − c),  δq_k = J_k⁺ (b_k − B_k x_B)
// Positions (legs < 6 DoF): Gauss–Newton on this, R_B ← R_B exp(δω), p_B ← p_B + R_B δv,
// q ← clamp(q + δq), steps limited to 0.1; warm-started from the last step it converges in 1–3
// iterations. The soles are held to 1e-6 (reported as exact; 1e-10 in practice) where the closed
// chain is regular. It is singular when the legs' unresisted wrenches are collinear: 5-DoF legs
// without ankle roll and parallel feet (H1 standing with the toes straight ahead, rank A = 11);
// there the feet-fixed set is a cone, first-order methods stall at ~0.5 mm, and the robot config
// should stand with the toes out (models/h1: 0.1 rad, smallest singular value 0.046).
// Rates (any legs): velocities with b_k = 0 and e_B = v_B; accelerations with e_B = a_B and
// b_k = −R̂ᵀ (J̇q̇)_k, the sole's classical acceleration at zero base and leg accelerations.
//   square legs: x_B = e_B,  q̇_k = −J_k⁻¹ B_k v_B,  q̈_k = −J_k⁻¹ (B_k a_B + R̂ᵀ (J̇q̇)_k)   (paper eq. 19–20)
// Scratch is owned: one DoubleSupport per thread. No allocation after construction.
#pragma once

#include <Eigen/QR>

#include "mrac/data.hpp"
#include "mrac/ik/leg_ik.hpp"

namespace mrac::ik {

struct DoubleSupportResult {
  bool feet_exact = false;  // both soles within 1e-9 m / 1e-9 rad of their fixed poses
  bool torso_exact = false;  // the base at its target (within 1e-9)
  bool within_limits = true;  // false if a leg joint had to be clamped at its URDF limit
  double foot_position_error = 0, foot_rotation_error = 0;  // max over the two soles
  double torso_position_error = 0, torso_rotation_error = 0;  // base pose minus target
  int iterations = 0;
};

class DoubleSupport {
 public:
  /// Feet fixed where the configuration q_feet places them.
  DoubleSupport(const Robot& robot, const Eigen::Ref<const VecX>& q_feet);

  /// Fixes the feet where q_feet places them.
  void setFeet(const Eigen::Ref<const VecX>& q_feet);
  /// Fixes the soles at given world poses (stepping: the stance soles at their footholds, a swinging
  /// sole at its planned pose of this instant).
  void setSoles(const Pose& right, const Pose& left);

  const LegChain& leg(int side) const { return legs_[side]; }
  const Pose& sole(int side) const { return X_WS_[side]; }
  bool squareLegs() const { return square_; }
  const Robot& robot() const { return robot_; }

  /// Base pose nearest to X_WB_target with both soles fixed; writes q's base and leg entries (the
  /// leg entries on input are the warm start; the other entries are not touched).
  DoubleSupportResult solve(const Pose& X_WB_target, Eigen::Ref<VecX> q);

  /// Base and leg entries of v (nv) with both soles at rest and the base twist nearest to v_B
  /// (body coordinates [ω_B; v_B]); for square legs the base twist is v_B.
  void velocities(const Eigen::Ref<const VecX>& q, const Vec6& v_B, Eigen::Ref<VecX> v);
  /// The same with the soles moving: sole_twist[k] = [ω; ṗ] of sole k (world) instead of at rest
  /// (b_k = [R_Bᵀ ω_k; R_Bᵀ ṗ_k]).
  void velocities(const Eigen::Ref<const VecX>& q, const Vec6& v_B, const Vec6 sole_twist[2], Eigen::Ref<VecX> v);

  /// Base and leg entries of a (nv) with both soles' accelerations zero and the base acceleration
  /// nearest to a_B; the upper-body entries of a are kept. `data`: scratch for the kinematics.
  void accelerations(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, const Vec6& a_B,
                     Eigen::Ref<VecX> a, Data& data);
  /// The same with the soles accelerating: sole_acceleration[k] = [ω̇; p̈] of sole k (world, classical).
  void accelerations(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, const Vec6& a_B,
                     const Vec6 sole_acceleration[2], Eigen::Ref<VecX> a, Data& data);

  /// L ((n_R + n_L) x 6): the leg rates (right leg then left, chain order) for each unit base twist
  /// (body coordinates) with both soles at rest: q̇_legs = L v_B (legs < 6 DoF: of the projected twist).
  void legRateMatrix(const Eigen::Ref<const VecX>& q, Eigen::Ref<MatX> L);

  /// The soles' pose errors at q (world): max position error (m) and max rotation error (rad).
  void soleErrors(const Eigen::Ref<const VecX>& q, double& position_error, double& rotation_error) const;

  double rotation_weight = 0.04;  // w_rot (m²/rad²) of the base-pose compromise (legs < 6 DoF)
  int gn_iterations = 20;  // Gauss–Newton iterations per solve (legs < 6 DoF)
  double constraint_damping = 1e-10;  // relative damping of M W⁻¹ Mᵀ (legs < 6 DoF)

 private:
  using Vec12 = Eigen::Matrix<double, 12, 1>;
  using MatM = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 12, 6>;

  static constexpr int kMaxVars = 6 + 2 * kMaxLegDof;
  DoubleSupportResult solveNonSquare(const Pose& X_T, Eigen::Ref<VecX> q);
  // Leg Jacobians, sole positions and the null-space constraint M at q (legs and R_B).
  void linearise(const Eigen::Ref<const VecX>& q);
  // x_B and δq_k (written into dq_[k]) for the linearised problem with base error e_B and sole rhs b.
  void solveLinear(const Vec6& e_B, const Vec12& b, Vec6& x_B, double damping);

  const Robot& robot_;
  LegChain legs_[2];
  Pose X_WS_[2];
  bool square_ = false;
  LegVector ql_[2], dq_[2];
  LegVector lin_ql_[2];  // the leg angles of the last linearisation (S_B_, r_, Jl_, qr_, Q_)
  bool linearised_ = false;
  LegJacobian Jl_[2];
  Eigen::Matrix<double, 6, 6> Q_[2];  // QR of each leg Jacobian: Q (the last 6 − n columns span the left null space)
  Eigen::HouseholderQR<LegJacobian> qr_[2];
  Vec3 r_[2];
  Pose S_B_[2];  // the soles in base coordinates at the last linearise
};

}  // namespace mrac::ik
