// mrac::optimise: the project's only Ipopt user, a CMake target of its own (lib/CMakeLists.txt), below
// the core: it sees Eigen and plain data, never the filter. No Ipopt type in this header.
//
// The problem is the general force distribution's (force_distribution_optimal.hpp, which sets it up
// from the feet and turns the solution into wrenches): the foot ZMPs x = (x_R, y_R, x_L, y_L) that
// minimise the paper's sum of ankle-torque norms, smoothed, subject to collinearity with the net ZMP,
// the net ZMP between them and each inside its sole.
//
// Process-wide state: none of its own. Ipopt 3.11's HSL loader is a process-wide table; the dense
// linear solver below goes into it only when the application says so (registerDenseMa27), never as
// a side effect of linking or of solving.
#pragma once

#include <array>
#include <memory>

#include "mrac/filter/support_region.hpp"  // Vec2, ConvexPolygon::kMaxVertices (header only)
#include "mrac/spatial.hpp"

namespace mrac::optimise {

struct FootZmpProblem {
  static constexpr int kMaxEdges = 2 * ConvexPolygon::kMaxVertices;
  Vec6 f_net = Vec6::Zero();  // net wrench [n; f] about the world origin
  Vec3 p = Vec3::Zero();  // net ZMP (its z is the ground plane's)
  double n_z = 0.0;  // vertical moment of f_net about p
  Pose ankle[2];  // X_WA of the right (0) and left (1) ankle
  // Sole k's half-planes n·x <= d: edges[0] for the right sole, then edges[1] for the left.
  std::array<Vec2, kMaxEdges> n;
  std::array<double, kMaxEdges> d;
  int edges[2] = {0, 0};
  Vec2 u_perp = Vec2::UnitX();  // unit, perpendicular to the ankle line
  // Objective weights (force_distribution_optimal.hpp's Options).
  double roll_weight = 1.0, pitch_weight = 1.0, smoothing = 1e-4, even_weight = 1e-2, tie_weight = 1e-4,
         distance_eps = 1e-6;

  /// The smoothed objective J(x) [m of lever arm], its gradient and the lower triangle (row-major, 10
  /// entries) of its Hessian.
  double objective(const double x[4]) const;
  void gradient(const double x[4], double grad[4]) const;
  void hessian(const double x[4], double lower[10]) const;
};

struct SolverSettings {
  double tolerance = 1e-10;  // Ipopt's tol
  int max_iterations = 200;
};

/// Ipopt applications re-used for every solve of the same-shaped problem (ReOptimizeTNLP). A warm solve
/// tries, in order: Newton's method on the KKT conditions of the previous solution's active set
/// (accepted only as a KKT point of the whole problem to `tolerance`; no Ipopt call), Ipopt from the
/// previous primal-dual solution, Ipopt from its default start. Not thread-safe: one per thread.
class FootZmpSolver {
 public:
  explicit FootZmpSolver(const SolverSettings& settings);
  ~FootZmpSolver();
  FootZmpSolver(const FootZmpSolver&) = delete;
  FootZmpSolver& operator=(const FootZmpSolver&) = delete;

  /// x: the start in, the solution out. warm: x and the multipliers are the previous solve's, on a
  /// problem with the same number of sole edges. False when Ipopt fails (or gives a non-finite point);
  /// x is then unspecified.
  bool solve(const FootZmpProblem& problem, double x[4], bool warm);
  /// Ipopt iterations of the last solve (0: the Newton step on the previous active set sufficed).
  int lastIterations() const;
  /// "ma27" (a registered MA27: registerDenseMa27's, or an HSL library the program loaded) or "mumps".
  const char* linearSolver() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The application's choice, once per process and before any solve (the `mrac` CLI makes it in main;
/// tests and benchmarks say so where they need it): give Ipopt's HSL loader a dense MA27 (Bunch-Kaufman
/// LDLᵀ by LAPACK, exact inertia), which solves this 4-variable problem's KKT systems in microseconds
/// where MUMPS, the only linear solver of Debian's Ipopt 3.11, spends ~7 M instructions per call. It is
/// then what every Ipopt user of the process gets for linear_solver=ma27 (dense: for small problems
/// only). Leaves an MA27 that is already available (an HSL library the program loaded) in place.
/// Returns true when an MA27 is available afterwards; false on Ipopt builds without the loader
/// (3.12+: configure says so), where solves use MUMPS. Thread-safe.
bool registerDenseMa27();

}  // namespace mrac::optimise
