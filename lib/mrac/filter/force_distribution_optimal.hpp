// The general force distribution (paper §VI, eq. 39 and the minimisation that follows), for feet
// that are not side by side. Solved with Ipopt behind this header (no Ipopt types here).
//
// Variables:   foot ZMPs p_R = (x_R, y_R), p_L = (x_L, y_L) on the ground (world; z = the net ZMP's)
// Objective:   the paper's Σ_k ‖[n_x n_y]_A,k‖ (a sum of norms, not of squares), with n_A,k from (31-38),
//              η by distance with d_k = √(‖p_k − p‖² + ε_d²), as lever arms ℓ_k = [√w_roll n_x, √w_pitch n_y]_A,k / f_z
//              (metres: well-conditioned for Ipopt's tolerances) and the norm made smooth:
//                J = Σ_k √(‖ℓ_k‖² + ε²)  +  w_even Σ_k ‖ℓ_k‖²  +  w_tie ((p_R − p_L) · u_⊥)²
//              √(‖ℓ‖² + ε²) is within ε of ‖ℓ‖ (ε = 1e-4 m: 0.05 N·m per foot at 500 N) and has the
//              curvature 1/ε at ℓ = 0, where one foot's torque vanishes. Two tiny tie-breaks: the sum of
//              norms is often flat along a curve of splits (the two torques parallel, only their sum
//              fixed), w_even picks the most even one of them (the sum-of-squares choice); w_tie, the
//              ZMP line parallel to the ankle line (u_⊥ ⊥ the ankle line: the paper's geometric choice).
// Constraints: (p_R − p) × (p_L − p) = 0          collinear (39)
//              (p_R − p) · (p_L − p) <= 0          the net ZMP between the foot ZMPs
//              p_k inside sole k                   one linear inequality per sole edge
// Gradient: exact in the outer norm, ∂ℓ/∂x by central differences (4 variables); Hessian: exact in the
// outer norm, the levers' second derivatives by second differences, the constraints' exactly.
// Warm-started from the previous step. Solved by mrac::optimise (lib/mrac/optimise/foot_zmp_solver.hpp,
// the only Ipopt user); its linear solver is MUMPS unless the application registered the dense MA27
// (optimise::registerDenseMa27, docs/performance.md).
#pragma once

#include <memory>

#include "mrac/filter/force_distribution.hpp"

namespace mrac {

class GeneralDistributor {
 public:
  struct Options {
    double roll_weight = 1.0, pitch_weight = 1.0;
    double smoothing = 1e-4;  // ε of the smooth norm √(‖ℓ‖² + ε²) [m of lever arm]
    double even_weight = 1e-2;  // w_even [1/m]: among equal sums of norms, the most even torques
    double tie_weight = 1e-4;  // w_tie [1/m]
    double distance_eps = 1e-6;  // ε_d of the smoothed distance [m]
    double tolerance = 1e-10;  // Ipopt tol, on the scaled objective (lever arms in metres; 1e-12 took 20
                               // iterations per warm-started solve where 1e-10 takes 6-8, same split)
    int max_iterations = 200;
  };
  explicit GeneralDistributor(const Options& options);
  ~GeneralDistributor();

  /// Solves for the foot wrenches; false when Ipopt does not converge (out untouched then).
  bool solve(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], Distribution& out);
  void resetWarmStart();
  int lastIterations() const;
  const Options& options() const;
  /// Ipopt's linear solver for this distributor: "ma27" or "mumps" (optimise::registerDenseMa27).
  const char* linearSolver() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The paper's objective for given foot ZMPs, Σ_k √(w_roll n_x² + w_pitch n_y² + (ε f_z)²)_A,k [N·m], with
/// the smooth norm above (no tie-break terms): for tests and reports.
double ankleTorqueObjective(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], const Vec3 foot_zmp[2],
                            double roll_weight, double pitch_weight, double smoothing = 1e-4);

}  // namespace mrac
