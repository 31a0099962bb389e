// mrac::optimise (foot_zmp_solver.hpp): the Ipopt problem of the general force distribution. The only
// file of the project that sees Ipopt.
//
// Linear solver: Ipopt solves one symmetric indefinite KKT system per iteration. Debian's Ipopt 3.11
// ships MUMPS only, whose fixed cost per call (~7 M instructions, mostly set-up and save/restore of its
// structures) dwarfs a 4-variable problem. Ipopt's HSL loader lets a program register its own MA27
// routines (LSL_setMA27); registerDenseMa27 offers a dense one, when the application asks: the KKT
// matrix assembled from Ipopt's triplets, Bunch-Kaufman LDLᵀ by LAPACK (dsytrf/dsytrs), the inertia
// counted from D's 1x1 and 2x2 blocks (Sylvester), singular when a pivot block vanishes. Stateless (all
// storage in Ipopt's arrays), so threads need no lock.
//
// Timing: Ipopt 3.11 times every task of every iteration with getrusage (about 300 calls per
// iteration; the option to turn this off, timing_statistics, came with 3.14 and is used there): on a
// VM each call is a system call, ~70 % of an iteration's time. We do not intercept it; the cost is
// kept down by calling Ipopt less: a warm solve first tries Newton's method on the previous solution's
// active set (newtonOnActiveSet, certified by the KKT conditions), and only when that fails runs
// Ipopt from the previous primal-dual point (Run, makeApp), then, if that fails too, from Ipopt's
// default start.
#include <IpoptConfig.h>

#include <Eigen/LU>

#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>

#if MRAC_IPOPT_HSL_LOADER
#include <HSLLoader.h>
#endif

#include "mrac/optimise/foot_zmp_solver.hpp"

extern "C" {
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work, const int* lwork,
             int* info);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info);
}

namespace mrac::optimise {

namespace {

using Vec4 = Eigen::Vector4d;

#if MRAC_IPOPT_HSL_LOADER
// MA27's calling conventions as Ipopt's Ma27TSolverInterface uses them (1-based triplets; INFO(1)
// status: 0 ok, -3/-4 integer/real workspace too small with the size needed in INFO(2), 3 singular;
// INFO(5)/INFO(6) recommended real/integer workspace; INFO(15) negative eigenvalues).
// Storage: A = [values (nz) | dense lower factor (n x n, column-major) | LAPACK work (kWork n)],
//          IW = [nz, pivots (n)].
namespace dense_ma27 {
constexpr int kWork = 64;
int realSpace(int n, int nz) { return nz + n * n + kWork * n; }

void ma27id(ipfint* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

void ma27ad(ipfint* N, ipfint* NZ, const ipfint* irn, const ipfint* icn, ipfint*, ipfint*, ipfint*, ipfint*,
            ipfint* nsteps, ipfint*, ipfint*, double*, ipfint* info, double* ops) {
  std::fill(info, info + 20, 0);
  for (int k = 0; k < *NZ; ++k)
    if (irn[k] < 1 || irn[k] > *N || icn[k] < 1 || icn[k] > *N) info[0] = 1;  // Ipopt: fatal
  info[4] = realSpace(*N, *NZ);
  info[5] = *N + 1;
  *nsteps = 1;
  *ops = static_cast<double>(*N) * *N * *N / 3.0;
}

void ma27bd(ipfint* N, ipfint* NZ, const ipfint* irn, const ipfint* icn, double* a, ipfint* la, ipfint* iw, ipfint* liw,
            ipfint*, ipfint*, ipfint* maxfrt, ipfint*, ipfint*, double*, ipfint* info) {
  std::fill(info, info + 20, 0);
  const int n = *N, nz = *NZ;
  if (*la < realSpace(n, nz)) {
    info[0] = -4;
    info[1] = realSpace(n, nz);
    return;
  }
  if (*liw < n + 1) {
    info[0] = -3;
    info[1] = n + 1;
    return;
  }
  double* F = a + nz;
  std::fill(F, F + static_cast<size_t>(n) * n, 0.0);
  double amax = 0;
  for (int k = 0; k < nz; ++k) {  // duplicates add up, as in MA27
    int i = irn[k] - 1, j = icn[k] - 1;
    if (i < j) std::swap(i, j);
    F[i + static_cast<size_t>(j) * n] += a[k];
  }
  for (size_t k = 0; k < static_cast<size_t>(n) * n; ++k) amax = std::max(amax, std::abs(F[k]));
  iw[0] = nz;
  int* ipiv = iw + 1;
  const int lwork = kWork * n;
  int lapack_info = 0;
  dsytrf_("L", &n, F, &n, ipiv, F + static_cast<size_t>(n) * n, &lwork, &lapack_info);
  *maxfrt = n;
  if (lapack_info < 0) {
    info[0] = -1;  // Ipopt: fatal
    return;
  }
  const double tiny = 1e-14 * std::max(amax, 1e-300) * n;
  int negative = 0, rank = 0;
  for (int k = 0; k < n;) {
    if (ipiv[k] > 0) {  // 1x1 block
      const double d = F[k + static_cast<size_t>(k) * n];
      if (std::abs(d) > tiny) ++rank;
      negative += d < 0;
      k += 1;
    } else {  // 2x2 block in rows k, k+1
      const double d11 = F[k + static_cast<size_t>(k) * n], d21 = F[k + 1 + static_cast<size_t>(k) * n],
                   d22 = F[k + 1 + static_cast<size_t>(k + 1) * n];
      const double det = d11 * d22 - d21 * d21;
      if (det < 0) {
        negative += 1;
        rank += 2;
      } else {
        negative += 2 * (d11 + d22 < 0);
        rank += std::abs(det) > tiny * tiny ? 2 : 1;
      }
      k += 2;
    }
  }
  info[14] = negative;
  if (rank < n || lapack_info > 0) {
    info[0] = 3;  // singular: Ipopt regularises and tries again
    info[1] = rank;
  }
}

void ma27cd(ipfint* N, double* a, ipfint*, ipfint* iw, ipfint*, double*, ipfint*, double* rhs, ipfint*, ipfint*,
            ipfint*, double*) {
  const int n = *N, one = 1;
  int lapack_info = 0;
  dsytrs_("L", &n, &one, a + iw[0], &n, iw + 1, rhs, &n, &lapack_info);
}
}  // namespace dense_ma27
#endif  // MRAC_IPOPT_HSL_LOADER

// The objective's evaluation (foot_zmp_solver.hpp, force_distribution_optimal.hpp for the formulas).
struct Eval {
  const FootZmpProblem& pb;
  // The weighted ankle torques as lever arms: ℓ = [√w_roll n_A,R,x, √w_pitch n_A,R,y, √w_roll n_A,L,x,
  // √w_pitch n_A,L,y] / f_z [m] (31-38, η by the smoothed distances). Smooth in x.
  void levers(const double* x, double l[4]) const {
    const Vec2 pR(x[0], x[1]), pL(x[2], x[3]);
    const Vec2 p2 = pb.p.head<2>();
    const double e2 = pb.distance_eps * pb.distance_eps;
    const double dR = std::sqrt((pR - p2).squaredNorm() + e2), dL = std::sqrt((pL - p2).squaredNorm() + e2);
    const double eta[2] = {dL / (dR + dL), dR / (dR + dL)};
    const Vec3 f = pb.f_net.tail<3>();
    const double wr = std::sqrt(pb.roll_weight) / f.z(), wp = std::sqrt(pb.pitch_weight) / f.z();
    const Vec2 pk[2] = {pR, pL};
    for (int s = 0; s < 2; ++s) {
      const Vec3 z(pk[s].x(), pk[s].y(), pb.p.z());
      const Vec3 nA = pb.ankle[s].R.transpose() * ((z - pb.ankle[s].p).cross(eta[s] * f) + Vec3(0, 0, eta[s] * pb.n_z));
      l[2 * s] = wr * nA.x();
      l[2 * s + 1] = wp * nA.y();
    }
  }
  // The objective as a function of the levers (without the tie term), its gradient g = ∂J/∂ℓ and its
  // Hessian (block-diagonal per foot: 2 x 2 blocks).
  double leverObjective(const double l[4], double g[4], double H[2][3]) const {
    const double e2 = pb.smoothing * pb.smoothing;
    double J = 0;
    for (int s = 0; s < 2; ++s) {
      const double a = l[2 * s], b = l[2 * s + 1], r = std::sqrt(a * a + b * b + e2);
      J += r + pb.even_weight * (a * a + b * b);
      g[2 * s] = a / r + 2 * pb.even_weight * a;
      g[2 * s + 1] = b / r + 2 * pb.even_weight * b;
      const double r3 = r * r * r;  // ∇²r = (I r² − ℓ ℓᵀ) / r³
      H[s][0] = (r * r - a * a) / r3 + 2 * pb.even_weight;
      H[s][1] = -a * b / r3;
      H[s][2] = (r * r - b * b) / r3 + 2 * pb.even_weight;
    }
    return J;
  }
  double tie(const double* x) const {
    const double t = (Vec2(x[0], x[1]) - Vec2(x[2], x[3])).dot(pb.u_perp);
    return pb.tie_weight * t * t;
  }
  double objective(const double* x) const {
    double l[4], g[4], H[2][3];
    levers(x, l);
    return leverObjective(l, g, H) + tie(x);
  }
  // ∂ℓ/∂x by central differences (h = 1e-7 m; ℓ varies over decimetres).
  void leverJacobian(const double* x, double Jl[4][4]) const {
    double xx[4] = {x[0], x[1], x[2], x[3]}, lp[4], lm[4];
    const double h = 1e-7;
    for (int j = 0; j < 4; ++j) {
      xx[j] = x[j] + h;
      levers(xx, lp);
      xx[j] = x[j] - h;
      levers(xx, lm);
      xx[j] = x[j];
      for (int i = 0; i < 4; ++i) Jl[i][j] = (lp[i] - lm[i]) / (2 * h);
    }
  }
  void gradient(const double* x, double* grad) const {
    double l[4], g[4], H[2][3], Jl[4][4];
    levers(x, l);
    leverObjective(l, g, H);
    leverJacobian(x, Jl);
    const double t = (Vec2(x[0], x[1]) - Vec2(x[2], x[3])).dot(pb.u_perp);
    const double dt[4] = {pb.u_perp.x(), pb.u_perp.y(), -pb.u_perp.x(), -pb.u_perp.y()};
    for (int j = 0; j < 4; ++j) {
      grad[j] = 2 * pb.tie_weight * t * dt[j];
      for (int i = 0; i < 4; ++i) grad[j] += g[i] * Jl[i][j];
    }
  }
  // Lower triangle (row-major, 10 entries) of the objective's Hessian: Jℓᵀ ∇²_ℓJ Jℓ (exact in the outer
  // norm, whose curvature near ℓ = 0 is 1/ε) + Σ_i g_i ∇²ℓ_i (second differences of the smooth levers,
  // h = 1e-4 m) + the tie term's.
  void hessian(const double* x, double* out) const {
    double l[4], g[4], H[2][3], Jl[4][4];
    levers(x, l);
    leverObjective(l, g, H);
    leverJacobian(x, Jl);
    double xx[4] = {x[0], x[1], x[2], x[3]};
    const double h = 1e-4;
    auto lev = [&](int i, double di, int j, double dj, double* lv) {
      xx[i] += di;
      xx[j] += dj;
      levers(xx, lv);
      xx[i] -= di;
      xx[j] -= dj;
    };
    const double dtie[4] = {pb.u_perp.x(), pb.u_perp.y(), -pb.u_perp.x(), -pb.u_perp.y()};
    int z = 0;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c <= r; ++c, ++z) {
        double v = 2 * pb.tie_weight * dtie[r] * dtie[c];
        for (int s = 0; s < 2; ++s) {
          const double a_r = Jl[2 * s][r], b_r = Jl[2 * s + 1][r], a_c = Jl[2 * s][c], b_c = Jl[2 * s + 1][c];
          v += a_r * (H[s][0] * a_c + H[s][1] * b_c) + b_r * (H[s][1] * a_c + H[s][2] * b_c);
        }
        double d2[4];
        if (r == c) {
          double lp[4], lm[4];
          lev(r, h, r, 0, lp);
          lev(r, -h, r, 0, lm);
          for (int i = 0; i < 4; ++i) d2[i] = (lp[i] - 2 * l[i] + lm[i]) / (h * h);
        } else {
          double pp[4], pm[4], mp[4], mm[4];
          lev(r, h, c, h, pp);
          lev(r, h, c, -h, pm);
          lev(r, -h, c, h, mp);
          lev(r, -h, c, -h, mm);
          for (int i = 0; i < 4; ++i) d2[i] = (pp[i] - pm[i] - mp[i] + mm[i]) / (4 * h * h);
        }
        for (int i = 0; i < 4; ++i) v += g[i] * d2[i];
        out[z] = v;
      }
  }
};

// The constraints g(x) <= gu (g_0 = 0 an equality) of get_bounds_info/eval_g, value and gradient of one.
double constraint(const FootZmpProblem& pb, const Vec4& x, int k, Vec4& grad) {
  const double ax = x[0] - pb.p.x(), ay = x[1] - pb.p.y(), bx = x[2] - pb.p.x(), by = x[3] - pb.p.y();
  if (k == 0) {
    grad = Vec4(by, -bx, -ay, ax);
    return ax * by - ay * bx;
  }
  if (k == 1) {
    grad = Vec4(bx, by, ax, ay);
    return ax * bx + ay * by;
  }
  const int e = k - 2, s = e < pb.edges[0] ? 0 : 1;
  grad.setZero();
  grad[2 * s] = pb.n[e].x();
  grad[2 * s + 1] = pb.n[e].y();
  return pb.n[e].dot(Vec2(x[2 * s], x[2 * s + 1])) - pb.d[e];
}

// The warm start's fast path: Newton's method on the KKT conditions of the previous solution's active
// set (the collinearity, and each inequality whose multiplier is positive), from the previous
// primal-dual point. Accepted only as a KKT point of the whole problem: stationarity and the active
// constraints to `tol` (unscaled: at least as strict as Ipopt's scaled tol), every other constraint
// satisfied, every active inequality's multiplier non-negative (up to 3 changes of the active set on
// the way: a constraint dropped for a negative multiplier, one added when violated). Otherwise (the active set changed,
// Newton did not converge in 30 steps or took a long one) Ipopt solves the step. Convergence is
// linear rather than quadratic (the objective's Hessian is by second differences), 5-25 steps on the
// filter benchmark, where 96 % of the warm solves end here. x and lambda (m entries, Ipopt's
// sign convention) are updated on success only.
bool newtonOnActiveSet(const FootZmpProblem& pb, double x_io[4], double* lambda_io, int m, double tol) {
  constexpr double kActive = 1e-6;  // multipliers of inactive constraints are ~μ/slack ≈ 1e-8
  int act[4], na = 0;
  act[na++] = 0;
  for (int k = 1; k < m; ++k)
    if (lambda_io[k] > kActive) {
      if (na == 4) return false;  // degenerate (more active constraints than variables)
      act[na++] = k;
    }
  using Kkt = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
  using KVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>;
  Vec4 x(x_io[0], x_io[1], x_io[2], x_io[3]);
  double lam[4];
  for (int a = 0; a < na; ++a) lam[a] = lambda_io[act[a]];
  int changes = 0;
  for (int it = 0; it < 30; ++it) {  // ~5 µs each: cheaper than one Ipopt iteration until ~50
    double grad[4], xv[4] = {x[0], x[1], x[2], x[3]};
    pb.gradient(xv, grad);
    Kkt K = Kkt::Zero(4 + na, 4 + na);
    KVec r(4 + na);
    Vec4 rd(grad[0], grad[1], grad[2], grad[3]);
    for (int a = 0; a < na; ++a) {
      Vec4 ga;
      r[4 + a] = constraint(pb, x, act[a], ga);
      rd += lam[a] * ga;
      K.block<1, 4>(4 + a, 0) = ga.transpose();
      K.block<4, 1>(0, 4 + a) = ga;
    }
    r.head<4>() = rd;
    if (r.cwiseAbs().maxCoeff() <= tol) {
      // A KKT point of the current active set. Drop the inequality with the most negative multiplier,
      // or add the most violated one, and go on (at most 3 changes), else it is one of the problem.
      int drop = -1;
      for (int a = 1; a < na; ++a)
        if (lam[a] < 0 && (drop < 0 || lam[a] < lam[drop])) drop = a;
      if (drop >= 0) {
        if (++changes > 3) return false;
        for (int a = drop; a + 1 < na; ++a) act[a] = act[a + 1], lam[a] = lam[a + 1];
        --na;
        continue;
      }
      int add = -1;
      double worst = tol;
      for (int k = 1; k < m; ++k) {
        bool active = false;
        for (int a = 0; a < na; ++a) active |= act[a] == k;
        Vec4 gk;
        const double v = active ? 0.0 : constraint(pb, x, k, gk);
        if (v > worst) worst = v, add = k;
      }
      if (add >= 0) {
        if (++changes > 3 || na == 4) return false;
        act[na] = add;
        lam[na++] = 0.0;
        continue;
      }
      for (int i = 0; i < 4; ++i) x_io[i] = x[i];
      for (int k = 0; k < m; ++k) lambda_io[k] = 0.0;
      for (int a = 0; a < na; ++a) lambda_io[act[a]] = lam[a];
      return true;
    }
    double h[10];
    pb.hessian(xv, h);
    int z = 0;
    for (int rr = 0; rr < 4; ++rr)
      for (int c = 0; c <= rr; ++c, ++z) K(rr, c) = K(c, rr) = h[z];
    // The collinearity's and the between constraint's (constant) Hessians, as in eval_h.
    for (int a = 0; a < na && act[a] <= 1; ++a) {
      if (act[a] == 0) {
        K(3, 0) += lam[a], K(0, 3) += lam[a];
        K(2, 1) -= lam[a], K(1, 2) -= lam[a];
      } else {
        K(2, 0) += lam[a], K(0, 2) += lam[a];
        K(3, 1) += lam[a], K(1, 3) += lam[a];
      }
    }
    const Eigen::FullPivLU<Kkt> lu(K);
    if (!lu.isInvertible()) return false;
    const KVec step = lu.solve(-r);
    // A step beyond 2 cm is not a small correction of the previous step's solution: Ipopt decides.
    if (!step.allFinite() || step.head<4>().cwiseAbs().maxCoeff() > 0.02) return false;
    x += step.head<4>();
    for (int a = 0; a < na; ++a) lam[a] += step[4 + a];
  }
  return false;
}

class Nlp : public Ipopt::TNLP {
 public:
  const FootZmpProblem* pb = nullptr;
  double x0[4] = {0, 0, 0, 0};
  double xs[4] = {0, 0, 0, 0};
  bool ok = false;
  int iterations = 0;
  bool warm = false;  // lambda0 holds the previous solve's multipliers
  std::array<double, 2 + FootZmpProblem::kMaxEdges> lambda0{}, lambda_s{};

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 4;
    m = 2 + pb->edges[0] + pb->edges[1];
    nnz_jac = 4 + 4 + 2 * (pb->edges[0] + pb->edges[1]);
    nnz_h = 10;  // lower triangle of the 4 x 4 Hessian of the Lagrangian
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    for (int i = 0; i < n; ++i) {
      xl[i] = -1e19;
      xu[i] = 1e19;
    }
    gl[0] = gu[0] = 0.0;  // collinear
    gl[1] = -1e19;  // between
    gu[1] = 0.0;
    for (int k = 2; k < m; ++k) {
      gl[k] = -1e19;
      gu[k] = pb->d[k - 2];
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override {
    if (init_x)
      for (int i = 0; i < 4; ++i) x[i] = x0[i];
    if (init_z)  // no variable bounds: these multipliers are not used
      for (int i = 0; i < 4; ++i) z_L[i] = z_U[i] = 0.0;
    if (init_lambda)
      for (int k = 0; k < m; ++k) lambda[k] = warm ? lambda0[k] : 0.0;
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = pb->objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    pb->gradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    const double ax = x[0] - pb->p.x(), ay = x[1] - pb->p.y(), bx = x[2] - pb->p.x(), by = x[3] - pb->p.y();
    g[0] = ax * by - ay * bx;
    g[1] = ax * bx + ay * by;
    int k = 0;
    for (int s = 0; s < 2; ++s)
      for (int e = 0; e < pb->edges[s]; ++e, ++k) g[2 + k] = pb->n[k].x() * x[2 * s] + pb->n[k].y() * x[2 * s + 1];
    (void)m;
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      int z = 0;
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 4; ++c, ++z) {
          iRow[z] = r;
          jCol[z] = c;
        }
      int k = 0;
      for (int s = 0; s < 2; ++s)
        for (int e = 0; e < pb->edges[s]; ++e, ++k) {
          iRow[z] = 2 + k;
          jCol[z++] = 2 * s;
          iRow[z] = 2 + k;
          jCol[z++] = 2 * s + 1;
        }
      return true;
    }
    const double ax = x[0] - pb->p.x(), ay = x[1] - pb->p.y(), bx = x[2] - pb->p.x(), by = x[3] - pb->p.y();
    double* v = values;
    *v++ = by;  // ∂(ax by − ay bx)/∂(xR, yR, xL, yL)
    *v++ = -bx;
    *v++ = -ay;
    *v++ = ax;
    *v++ = bx;  // ∂(ax bx + ay by)
    *v++ = by;
    *v++ = ax;
    *v++ = ay;
    int k = 0;
    for (int s = 0; s < 2; ++s)
      for (int e = 0; e < pb->edges[s]; ++e, ++k) {
        *v++ = pb->n[k].x();
        *v++ = pb->n[k].y();
      }
    return true;
  }
  // Newton's method needs few iterations where L-BFGS needed tens: the objective's Hessian as
  // Problem::hessian says; the collinearity and between constraints are bilinear (constant Hessians),
  // the sole ones linear.
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (!values) {
      int z = 0;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c <= r; ++c, ++z) {
          iRow[z] = r;
          jCol[z] = c;
        }
      return true;
    }
    pb->hessian(x, values);
    for (int z = 0; z < 10; ++z) values[z] *= obj_factor;
    // g0 = ax by − ay bx: ∂²/∂xR∂yL = 1 (entry (3,0) = 6), ∂²/∂yR∂xL = −1 ((2,1) = 4).
    // g1 = ax bx + ay by: ∂²/∂xR∂xL = 1 ((2,0) = 3), ∂²/∂yR∂yL = 1 ((3,1) = 7).
    values[6] += lambda[0];
    values[4] -= lambda[0];
    values[3] += lambda[1];
    values[7] += lambda[1];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                         Ipopt::Number, const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities*) override {
    ok = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    iterations = ip_data ? ip_data->iter_count() : 0;
    for (int i = 0; i < 4; ++i) xs[i] = x[i];
    for (int k = 0; k < m; ++k) lambda_s[k] = lambda[k];
  }
};

}  // namespace

double FootZmpProblem::objective(const double x[4]) const { return Eval{*this}.objective(x); }
void FootZmpProblem::gradient(const double x[4], double grad[4]) const { Eval{*this}.gradient(x, grad); }
void FootZmpProblem::hessian(const double x[4], double lower[10]) const { Eval{*this}.hessian(x, lower); }

bool registerDenseMa27() {
#if MRAC_IPOPT_HSL_LOADER
  static std::mutex m;
  const std::lock_guard<std::mutex> lock(m);
  if (!LSL_isMA27available())
    LSL_setMA27(&dense_ma27::ma27ad, &dense_ma27::ma27bd, &dense_ma27::ma27cd, &dense_ma27::ma27id);
  return LSL_isMA27available() != 0;
#else
  return false;
#endif
}

// One Ipopt application per kind of start (Ipopt builds its iterate initialiser once, at the first
// OptimizeTNLP; ReOptimizeTNLP re-uses the algorithm objects while the problem's shape stays).
struct Run {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool solved_once = false;
  int edges[2] = {-1, -1};
  bool sameShape(const FootZmpProblem& pb) const {
    return solved_once && edges[0] == pb.edges[0] && edges[1] == pb.edges[1];
  }
  Ipopt::ApplicationReturnStatus solve(const Ipopt::SmartPtr<Nlp>& nlp, const FootZmpProblem& pb) {
    const bool re = sameShape(pb);
    solved_once = true;
    edges[0] = pb.edges[0];
    edges[1] = pb.edges[1];
    return re ? app->ReOptimizeTNLP(nlp) : app->OptimizeTNLP(nlp);
  }
};

struct FootZmpSolver::Impl {
  SolverSettings settings;
  Run cold, warm;
  Ipopt::SmartPtr<Nlp> nlp;
  int lambda_edges[2] = {-1, -1};  // the shape nlp->lambda_s belongs to
  int iterations = 0;
  const char* linear_solver = "mumps";
};

namespace {
Ipopt::SmartPtr<Ipopt::IpoptApplication> makeApp(const SolverSettings& s, const char* linear_solver, bool warm) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opts = app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetNumericValue("tol", s.tolerance);
  opts->SetNumericValue("acceptable_tol", 1e-9);
  opts->SetIntegerValue("max_iter", s.max_iterations);
#if IPOPT_VERSION_MAJOR > 3 || (IPOPT_VERSION_MAJOR == 3 && IPOPT_VERSION_MINOR >= 14)
  opts->SetStringValue("timing_statistics", "no");
#endif
  opts->SetStringValue("linear_solver", linear_solver);
  if (!warm) {
    opts->SetStringValue("mu_strategy", "adaptive");
  } else {
    // From the previous step's primal-dual solution, which is close: start the barrier at a small μ and
    // push the point and its multipliers off their bounds only as far as that μ needs (Ipopt's defaults,
    // 1e-3 and μ = 0.1, throw most of the warm start away), and let μ fall monotonically (the adaptive
    // strategy's quality-function search costs several extra evaluations per iteration). On the
    // filter benchmark: 6.2 iterations per solve instead of 8.2, each about half as expensive. A warm
    // solve that fails is repeated cold (Ipopt's default start), so the warm start never adds a failure.
    opts->SetStringValue("mu_strategy", "monotone");
    opts->SetStringValue("warm_start_init_point", "yes");
    opts->SetNumericValue("mu_init", 1e-8);
    for (const char* o : {"warm_start_bound_push", "warm_start_mult_bound_push", "warm_start_slack_bound_push",
                          "warm_start_slack_bound_frac", "warm_start_bound_frac"})
      opts->SetNumericValue(o, 1e-9);
  }
  app->Initialize();
  return app;
}
}  // namespace

FootZmpSolver::FootZmpSolver(const SolverSettings& s) : impl_(std::make_unique<Impl>()) {
  static std::mutex init_mutex;  // Ipopt's option registration is not thread-safe
  const std::lock_guard<std::mutex> lock(init_mutex);
  impl_->settings = s;
#if MRAC_IPOPT_HSL_LOADER
  if (LSL_isMA27available()) impl_->linear_solver = "ma27";
#endif
  impl_->cold.app = makeApp(s, impl_->linear_solver, false);
  impl_->warm.app = makeApp(s, impl_->linear_solver, true);
  impl_->nlp = new Nlp();
}

FootZmpSolver::~FootZmpSolver() = default;
int FootZmpSolver::lastIterations() const { return impl_->iterations; }
const char* FootZmpSolver::linearSolver() const { return impl_->linear_solver; }

bool FootZmpSolver::solve(const FootZmpProblem& problem, double x[4], bool warm) {
  Impl& I = *impl_;
  Nlp& nlp = *I.nlp;
  nlp.pb = &problem;
  auto finite = [&] {
    return std::isfinite(nlp.xs[0]) && std::isfinite(nlp.xs[1]) && std::isfinite(nlp.xs[2]) && std::isfinite(nlp.xs[3]);
  };
  // Warm: from the previous primal-dual solution (its multipliers are for the same constraints only).
  const bool have_lambda = I.lambda_edges[0] == problem.edges[0] && I.lambda_edges[1] == problem.edges[1];
  bool solved = false;
  int iterations = 0;
  const int m = 2 + problem.edges[0] + problem.edges[1];
  if (warm && have_lambda && newtonOnActiveSet(problem, x, nlp.lambda_s.data(), m, I.settings.tolerance)) {
    I.iterations = 0;
    return true;
  }
  if (warm && have_lambda) {
    for (int i = 0; i < 4; ++i) nlp.x0[i] = x[i];
    nlp.lambda0 = nlp.lambda_s;
    nlp.warm = true;
    nlp.ok = false;
    I.warm.solve(I.nlp, problem);
    solved = nlp.ok && finite();
    iterations = nlp.iterations;
  }
  // Cold, or the warm start failed: Ipopt's default initialisation from x (no multipliers).
  if (!solved) {
    for (int i = 0; i < 4; ++i) nlp.x0[i] = x[i];
    nlp.warm = false;
    nlp.ok = false;
    I.cold.solve(I.nlp, problem);
    solved = nlp.ok && finite();
    iterations += nlp.iterations;
  }
  I.iterations = iterations;
  if (!solved) {
    I.lambda_edges[0] = I.lambda_edges[1] = -1;
    return false;
  }
  I.lambda_edges[0] = problem.edges[0];
  I.lambda_edges[1] = problem.edges[1];
  for (int i = 0; i < 4; ++i) x[i] = nlp.xs[i];
  return true;
}

}  // namespace mrac::optimise
