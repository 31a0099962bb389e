// Strictly convex dense QP with bounds and general inequalities, by the dual active-set method of
// Goldfarb and Idnani (Math. Programming 27, 1983; the structure of QuadProg++).
//
//   Variables:   x (n)
//   Objective:   min ½ xᵀ H x + gᵀ x              H (n x n) symmetric positive definite
//   Constraints: lb ≤ x ≤ ub                      (n each; ±infinity = absent)
//                C x ≥ d                          C (m x n), m ≤ m_max
//
// Dual method: start at the unconstrained minimum −H⁻¹g, add the most violated constraint, take
// the step that keeps the active multipliers ≥ 0 (dropping a constraint when one reaches 0). The
// factors J = L⁻ᵀ Q (H = L Lᵀ) and the upper-triangular R of the active normals are updated with
// Givens rotations: O(n²) per change of the active set. Every iterate is optimal for the active
// subset, so the method stops exactly at the optimum or proves infeasibility.
// Workspace is sized in the constructor; solve() does not allocate.
#pragma once

#include <Eigen/Cholesky>
#include <vector>

#include "mrac/spatial.hpp"

namespace mrac::ik {

enum class QpStatus { Optimal, Infeasible, IterationLimit, NotConvex };

class BoxInequalityQp {
 public:
  BoxInequalityQp(int n, int m_max);

  int size() const { return n_; }
  /// Solves the QP; `C` and `d` hold at least m rows (only the first m are used). x is written
  /// (size n). On Infeasible/IterationLimit x is the last iterate (optimal for the active subset).
  QpStatus solve(const Eigen::Ref<const MatX>& H, const Eigen::Ref<const VecX>& g, const Eigen::Ref<const VecX>& lb,
                 const Eigen::Ref<const VecX>& ub, const Eigen::Ref<const MatX>& C, const Eigen::Ref<const VecX>& d,
                 int m, Eigen::Ref<VecX> x);

  /// After solve: number of active bounds and active general rows, and the active flags.
  int activeBounds() const { return active_bounds_; }
  int activeRows() const { return active_rows_; }
  bool lowerActive(int i) const { return state_[i] == kActive; }
  bool upperActive(int i) const { return state_[n_ + i] == kActive; }
  bool rowActive(int r) const { return state_[2 * n_ + r] == kActive; }
  /// Multiplier of general row r at the optimum (0 when inactive).
  double rowMultiplier(int r) const;
  int iterations() const { return iterations_; }

 private:
  enum : char { kInactive = 0, kActive = 1, kExcluded = 2 };
  double slack(int k, const Eigen::Ref<const VecX>& lb, const Eigen::Ref<const VecX>& ub,
               const Eigen::Ref<const MatX>& C, const Eigen::Ref<const VecX>& d, const VecX& x) const;
  void normal(int k, const Eigen::Ref<const MatX>& C);  // np_ = n_k
  bool addConstraint();
  void deleteConstraint(int k);

  int n_, m_max_;
  Eigen::LLT<MatX> llt_;
  MatX J_, R_;
  VecX d_, z_, r_, u_, np_, x_old_, u_old_;
  std::vector<int> A_, A_old_;
  std::vector<char> state_;
  int iq_ = 0;
  double R_norm_ = 1.0;
  int active_bounds_ = 0, active_rows_ = 0, iterations_ = 0;
};

}  // namespace mrac::ik
