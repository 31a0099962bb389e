// Inverse kinematics of one leg: the sole pose relative to the base link → the leg joints.
//
//   Chain: base (body 0) → leg joints q (n ≤ kMaxLegDof, every joint on the path from the base to the
//   foot must be a leg joint) → foot body → sole frame S.
//   Forward:  X_BS(q) = Π_i (λ(i)X_i(q_i))⁻¹ · X_foot,S                                  (base coordinates)
//   Jacobian: J (6 x n), rows [ω; ṗ_S] in base coordinates at the sole origin:
//             revolute column [z_i; z_i × (p_S − o_i)], prismatic [0; z_i].
//   Error:    e = [log₃(R_T R_Sᵀ); p_T − p_S]  (target T, 6)
//   Step:     Levenberg–Marquardt with Sugihara's damping, W = diag(w_rot I₃, I₃):
//             δq = (Jᵀ W J + (eᵀ W e + μ₀) I)⁻¹ Jᵀ W e,   q ← clamp(q + δq, lower, upper)
//             The damping vanishes with the error, so for a square leg (n = 6) the last steps are
//             Newton steps and the solution is exact to rounding; for n < 6 it is the weighted
//             least-squares sole pose.
// Reads the Model only (no Data); no allocation.
#pragma once

#include <string>
#include <vector>

#include "mrac/robot.hpp"

namespace mrac::ik {

constexpr int kMaxLegDof = 8;
using LegJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxLegDof>;
using LegVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxLegDof, 1>;

struct LegChain {
  int side = 0;  // kRight / kLeft
  int foot_body = -1;
  int sole_frame = -1;
  Pose X_foot_sole;  // the sole frame in the foot body
  std::vector<int> bodies;  // chain bodies, base side first (body i carries joint i − 1)
  std::vector<int> joints;  // actuated-joint indices, same order
  std::vector<int> q_index, v_index;  // their entries in q and in v (Model::jointQ, jointV)
  std::vector<double> lower, upper, velocity_limit;
  int knee = -1;  // index in the chain of the knee ("knee" in its name, else the middle joint)
  double knee_sign = 1.0;  // + when the knee bends with positive angles (sign of the standing angle)
  int dof() const { return static_cast<int>(bodies.size()); }
};

/// The leg of `side`. Throws ConfigError when a joint on the path from the base to the foot is not
/// one of the config's leg joints, or the leg has more than kMaxLegDof joints.
LegChain makeLegChain(const Robot& robot, int side);

/// X_BS(q) and, when J is not null, its Jacobian (base coordinates). q: the chain's joints (n).
Pose legForward(const Model& model, const LegChain& leg, const LegVector& q, LegJacobian* J = nullptr);

struct LegIkOptions {
  int max_iterations = 30;
  double tolerance = 1e-12;  // on ‖e_position‖ (m) and ‖e_rotation‖ (rad)
  double rotation_weight = 0.01;  // w_rot (m²/rad²): 1 rad weighs like 0.1 m
  double max_step = 0.4;  // rad per iteration (each joint)
  double damping = 1e-12;  // μ₀
};

struct LegIkResult {
  bool converged = false;
  int iterations = 0;
  double position_error = 0;  // m
  double rotation_error = 0;  // rad
};

/// Solves X_BS(q) = X_BS_target starting from q (the warm start), within the URDF limits.
LegIkResult solveLegIk(const Model& model, const LegChain& leg, const Pose& X_BS_target, LegVector& q,
                       const LegIkOptions& options = {});

/// Gathers / scatters the chain's joints from / into a configuration vector q (nq).
void gatherLeg(const LegChain& leg, const Eigen::Ref<const VecX>& q, LegVector& q_leg);
void scatterLeg(const LegChain& leg, const LegVector& q_leg, Eigen::Ref<VecX> q);

}  // namespace mrac::ik
