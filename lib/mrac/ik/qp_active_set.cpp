#include "mrac/ik/qp_active_set.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mrac::ik {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();
}  // namespace

BoxInequalityQp::BoxInequalityQp(int n, int m_max)
    : n_(n), m_max_(m_max), llt_(n), J_(MatX::Zero(n, n)), R_(MatX::Zero(n, n)), d_(VecX::Zero(n)), z_(VecX::Zero(n)),
      r_(VecX::Zero(n + 1)), u_(VecX::Zero(n + 1)), np_(VecX::Zero(n)), x_old_(VecX::Zero(n)),
      u_old_(VecX::Zero(n + 1)), A_(n + 1, -1), A_old_(n + 1, -1), state_(2 * n + m_max, kInactive) {}

double BoxInequalityQp::slack(int k, const Eigen::Ref<const VecX>& lb, const Eigen::Ref<const VecX>& ub,
                              const Eigen::Ref<const MatX>& C, const Eigen::Ref<const VecX>& d, const VecX& x) const {
  if (k < n_) return x(k) - lb(k);
  if (k < 2 * n_) return ub(k - n_) - x(k - n_);
  const int r = k - 2 * n_;
  return C.row(r).dot(x) - d(r);
}

void BoxInequalityQp::normal(int k, const Eigen::Ref<const MatX>& C) {
  if (k < 2 * n_) {
    np_.setZero();
    np_(k < n_ ? k : k - n_) = k < n_ ? 1.0 : -1.0;
  } else {
    np_ = C.row(k - 2 * n_).transpose();
  }
}

double BoxInequalityQp::rowMultiplier(int r) const {
  for (int i = 0; i < iq_; ++i)
    if (A_[i] == 2 * n_ + r) return u_(i);
  return 0.0;
}

// Givens rotations bring d = Jᵀ n_p to (d_0 .. d_iq, 0 ..): J's columns iq+1.. stay an orthonormal
// (in the H metric) basis of the null space of the active normals. Returns false when n_p is
// linearly dependent on the active normals.
bool BoxInequalityQp::addConstraint() {
  for (int j = n_ - 1; j >= iq_ + 1; --j) {
    double cc = d_(j - 1), ss = d_(j);
    const double h = std::hypot(cc, ss);
    if (h < kEps) continue;
    d_(j) = 0.0;
    ss /= h;
    cc /= h;
    if (cc < 0.0) {
      cc = -cc;
      ss = -ss;
      d_(j - 1) = -h;
    } else {
      d_(j - 1) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = 0; k < n_; ++k) {
      const double t1 = J_(k, j - 1), t2 = J_(k, j);
      J_(k, j - 1) = t1 * cc + t2 * ss;
      J_(k, j) = xny * (t1 + J_(k, j - 1)) - t2;
    }
  }
  ++iq_;
  for (int i = 0; i < iq_; ++i) R_(i, iq_ - 1) = d_(i);
  if (std::abs(d_(iq_ - 1)) <= kEps * R_norm_) return false;
  R_norm_ = std::max(R_norm_, std::abs(d_(iq_ - 1)));
  return true;
}

void BoxInequalityQp::deleteConstraint(int l) {
  int qq = -1;
  for (int i = 0; i < iq_; ++i)
    if (A_[i] == l) {
      qq = i;
      break;
    }
  if (qq < 0) return;
  for (int i = qq; i < iq_ - 1; ++i) {
    A_[i] = A_[i + 1];
    u_(i) = u_(i + 1);
    R_.col(i) = R_.col(i + 1);
  }
  A_[iq_ - 1] = A_[iq_];
  u_(iq_ - 1) = u_(iq_);
  A_[iq_] = -1;
  u_(iq_) = 0.0;
  for (int j = 0; j < iq_; ++j) R_(j, iq_ - 1) = 0.0;
  --iq_;
  if (iq_ == 0) return;
  for (int j = qq; j < iq_; ++j) {
    double cc = R_(j, j), ss = R_(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h < kEps) continue;
    cc /= h;
    ss /= h;
    R_(j + 1, j) = 0.0;
    if (cc < 0.0) {
      R_(j, j) = -h;
      cc = -cc;
      ss = -ss;
    } else {
      R_(j, j) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = j + 1; k < iq_; ++k) {
      const double t1 = R_(j, k), t2 = R_(j + 1, k);
      R_(j, k) = t1 * cc + t2 * ss;
      R_(j + 1, k) = xny * (t1 + R_(j, k)) - t2;
    }
    for (int k = 0; k < n_; ++k) {
      const double t1 = J_(k, j), t2 = J_(k, j + 1);
      J_(k, j) = t1 * cc + t2 * ss;
      J_(k, j + 1) = xny * (J_(k, j) + t1) - t2;
    }
  }
}

QpStatus BoxInequalityQp::solve(const Eigen::Ref<const MatX>& H, const Eigen::Ref<const VecX>& g,
                                const Eigen::Ref<const VecX>& lb, const Eigen::Ref<const VecX>& ub,
                                const Eigen::Ref<const MatX>& C, const Eigen::Ref<const VecX>& d, int m,
                                Eigen::Ref<VecX> x) {
  const int n = n_;
  if (m > m_max_ || H.rows() != n || g.size() != n || lb.size() != n || ub.size() != n || x.size() != n ||
      (m > 0 && (C.cols() != n || C.rows() < m || d.size() < m)))
    throw std::invalid_argument("BoxInequalityQp::solve: sizes do not match the workspace (n = " + std::to_string(n) +
                                ", m_max = " + std::to_string(m_max_) + ", m = " + std::to_string(m) + ")");
  const int total = 2 * n + m;
  iterations_ = 0;
  active_bounds_ = active_rows_ = 0;
  for (int k = 0; k < total; ++k) state_[k] = kInactive;

  llt_.compute(H);
  if (llt_.info() != Eigen::Success) return QpStatus::NotConvex;
  // Scale of the tolerance on violations: the problem's own numbers.
  double scale = 1.0;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(lb(i))) scale = std::max(scale, std::abs(lb(i)));
    if (std::isfinite(ub(i))) scale = std::max(scale, std::abs(ub(i)));
  }
  for (int r = 0; r < m; ++r) scale = std::max(scale, std::abs(d(r)));
  const double tol = 1e-12 * scale;
  const int max_iterations = 10 * (total + n) + 50;
  VecX& xv = x_old_;  // the iterate

  QpStatus status = QpStatus::Optimal;
  for (int attempt = 0; attempt < 8; ++attempt) {
    // Unconstrained minimum and the initial factors: H = L Lᵀ, J = L⁻ᵀ, no active constraint.
    iq_ = 0;
    R_norm_ = 1.0;
    for (int i = 0; i <= n; ++i) A_[i] = -1;
    u_.setZero();
    for (int k = 0; k < total; ++k)
      if (state_[k] == kActive) state_[k] = kInactive;
    J_.setIdentity();
    llt_.matrixU().solveInPlace(J_);  // U = Lᵀ, so J = U⁻¹ = L⁻ᵀ
    R_.setZero();
    xv = -g;
    llt_.solveInPlace(xv);
    status = QpStatus::Optimal;
    bool degenerate = false;

    while (status == QpStatus::Optimal && !degenerate) {
      // Step 1: the most violated inactive constraint p.
      int p = -1;
      double sp = -tol;
      for (int k = 0; k < total; ++k) {
        if (state_[k] != kInactive) continue;
        const double s = slack(k, lb, ub, C, d, xv);
        if (s < sp) {
          sp = s;
          p = k;
        }
      }
      if (p < 0) break;  // optimal
      normal(p, C);
      u_(iq_) = 0.0;  // multiplier of p
      A_[iq_] = p;

      // Step 2: move towards satisfying p, keeping the dual feasible.
      while (true) {
        if (++iterations_ > max_iterations) {
          status = QpStatus::IterationLimit;
          break;
        }
        d_.noalias() = J_.transpose() * np_;
        z_.noalias() = J_.rightCols(n - iq_) * d_.tail(n - iq_);  // primal direction
        for (int i = iq_ - 1; i >= 0; --i) {  // dual direction r = R⁻¹ d₁
          double s = d_(i);
          for (int j = i + 1; j < iq_; ++j) s -= R_(i, j) * r_(j);
          r_(i) = s / R_(i, i);
        }
        // Partial step length: the first active multiplier to reach zero.
        double t1 = kInf;
        int l = -1;
        for (int k = 0; k < iq_; ++k)
          if (r_(k) > 0.0 && u_(k) / r_(k) < t1) {
            t1 = u_(k) / r_(k);
            l = A_[k];
          }
        // Full step length: until p holds with equality.
        double t2 = kInf;
        const double znp = z_.dot(np_);
        if (z_.squaredNorm() > kEps * kEps && znp > 0.0) t2 = std::max(0.0, -sp) / znp;
        const double t = std::min(t1, t2);
        if (!(t < kInf)) {
          status = QpStatus::Infeasible;
          break;
        }
        if (!(t2 < kInf)) {  // n_p depends on the active normals: step in the dual only, drop l
          u_.head(iq_) -= t * r_.head(iq_);
          u_(iq_) += t;
          state_[l] = kInactive;
          deleteConstraint(l);
          continue;
        }
        xv += t * z_;
        u_.head(iq_) -= t * r_.head(iq_);
        u_(iq_) += t;
        if (t == t2) {  // full step: p joins the active set
          if (addConstraint()) {
            state_[p] = kActive;
          } else {
            state_[p] = kExcluded;  // numerically dependent: leave it out and start again
            degenerate = true;
          }
          break;
        }
        // Partial step: drop l and continue towards p from the new point.
        state_[l] = kInactive;
        deleteConstraint(l);
        sp = slack(p, lb, ub, C, d, xv);
      }
    }
    if (!degenerate) break;
  }

  x = xv;
  for (int i = 0; i < iq_; ++i) {
    if (A_[i] < 2 * n)
      ++active_bounds_;
    else
      ++active_rows_;
  }
  return status;
}

}  // namespace mrac::ik
