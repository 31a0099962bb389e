// The general force distribution (paper §VI, eq. 39 and the minimisation that follows), for feet
// that are not side by side. Solved with Ipopt behind this header (no Ipopt types here).
//
// Variables:   foot ZMPs p_R = (x_R, y_R), p_L = (x_L, y_L) on the ground (world; z = the net ZMP's)
// Objective:   Σ_k w_roll n_A,k,x² + w_pitch n_A,k,y²  (squared norms: smooth)
//              (divided by f_z², i.e. lever arms in metres) + w_tie ((p_R − p_L) · u_⊥)²,  u_⊥ ⊥ the ankle line: ties broken toward the paper's
//              geometric choice (ZMP line parallel to the ankle line); w_tie is tiny
//              with n_A,k from (31-38), η by distance with d_k = √(‖p_k − p‖² + ε²)
// Constraints: (p_R − p) × (p_L − p) = 0          collinear (39)
//              (p_R − p) · (p_L − p) <= 0          the net ZMP between the foot ZMPs
//              p_k inside sole k                   one linear inequality per sole edge
// Gradient of the objective by central differences (4 variables), constraint Jacobian exact,
// Hessian of the Lagrangian by second differences (objective) and exactly (constraints). Warm-started
// from the previous step. Ipopt's linear solver is a dense LDLᵀ we register in place of MUMPS
// (force_distribution_ipopt.cpp, docs/performance.md).
#pragma once

#include <memory>

#include "mrac/filter/force_distribution.hpp"

namespace mrac {

class GeneralDistributor {
 public:
  struct Options {
    double roll_weight = 1.0, pitch_weight = 1.0;
    double tie_weight = 1e-6;
    double distance_eps = 1e-6;  // ε of the smoothed distance [m]
    double tolerance = 1e-12;  // Ipopt tol, on the scaled objective (lever arms in metres, squared)
    int max_iterations = 200;
  };
  explicit GeneralDistributor(const Options& options);
  ~GeneralDistributor();

  /// Solves for the foot wrenches; false when Ipopt does not converge (out untouched then).
  bool solve(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], Distribution& out);
  void resetWarmStart();
  int lastIterations() const;
  const Options& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The objective above for given foot ZMPs (for tests and reports).
double ankleTorqueObjective(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], const Vec3 foot_zmp[2],
                            double roll_weight, double pitch_weight);

}  // namespace mrac
