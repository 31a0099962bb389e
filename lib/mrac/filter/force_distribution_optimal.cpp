// The general force distribution (force_distribution_optimal.hpp): the problem set up from the feet,
// solved by mrac::optimise (lib/mrac/optimise/foot_zmp_solver.hpp, the only Ipopt user), the solution
// turned into foot wrenches (31-38).
#include "mrac/filter/force_distribution_optimal.hpp"

#include <cmath>

#include "mrac/optimise/foot_zmp_solver.hpp"

namespace mrac {

namespace {
optimise::FootZmpProblem makeProblem(const Vec6& f_net, const Vec3& p, const FootContact feet[2],
                                     const GeneralDistributor::Options& o) {
  optimise::FootZmpProblem pb;
  pb.f_net = f_net;
  pb.p = p;
  pb.n_z = verticalMomentAbout(f_net, p);
  int k = 0;
  for (int s = 0; s < 2; ++s) {
    pb.ankle[s] = feet[s].ankle;
    const ConvexPolygon& poly = feet[s].sole_polygon;
    pb.edges[s] = poly.size();
    for (int i = 0; i < poly.size(); ++i, ++k) {
      const Vec2 e = poly.vertex((i + 1) % poly.size()) - poly.vertex(i);
      pb.n[k] = Vec2(e.y(), -e.x()).normalized();
      pb.d[k] = pb.n[k].dot(poly.vertex(i));
    }
  }
  const Vec2 line = (feet[1].ankle.p - feet[0].ankle.p).head<2>();
  pb.u_perp = Vec2(-line.y(), line.x()).normalized();
  pb.roll_weight = o.roll_weight;
  pb.pitch_weight = o.pitch_weight;
  pb.smoothing = o.smoothing;
  pb.even_weight = o.even_weight;
  pb.tie_weight = o.tie_weight;
  pb.distance_eps = o.distance_eps;
  return pb;
}
}  // namespace

struct GeneralDistributor::Impl {
  Options opt;
  optimise::FootZmpSolver solver;
  bool warm = false;
  double last[4] = {0, 0, 0, 0};
  int iterations = 0;
  explicit Impl(const Options& o) : opt(o), solver(optimise::SolverSettings{o.tolerance, o.max_iterations}) {}
};

GeneralDistributor::GeneralDistributor(const Options& o) : impl_(std::make_unique<Impl>(o)) {}
GeneralDistributor::~GeneralDistributor() = default;

void GeneralDistributor::resetWarmStart() { impl_->warm = false; }
int GeneralDistributor::lastIterations() const { return impl_->iterations; }
const GeneralDistributor::Options& GeneralDistributor::options() const { return impl_->opt; }
const char* GeneralDistributor::linearSolver() const { return impl_->solver.linearSolver(); }

bool GeneralDistributor::solve(const Vec6& f_net, const Vec3& p, const FootContact feet[2], Distribution& out) {
  Impl& I = *impl_;
  const optimise::FootZmpProblem pb = makeProblem(f_net, p, feet, I.opt);
  double x[4];
  if (I.warm) {
    for (int i = 0; i < 4; ++i) x[i] = I.last[i];
  } else {  // cold start: the sole centres
    for (int s = 0; s < 2; ++s) {
      const Vec2 c = feet[s].sole_polygon.centroid();
      x[2 * s] = c.x();
      x[2 * s + 1] = c.y();
    }
  }
  // On failure the caller falls back to the geometric split and says so in the step's status.
  if (!I.solver.solve(pb, x, I.warm)) {
    I.warm = false;
    return false;
  }
  I.iterations = I.solver.lastIterations();
  for (int i = 0; i < 4; ++i) I.last[i] = x[i];
  I.warm = true;
  const Vec3 zmp[2] = {Vec3(x[0], x[1], p.z()), Vec3(x[2], x[3], p.z())};
  splitByDistance(f_net, p, feet, zmp, out);
  out.status = DistributionStatus::Optimised;
  return true;
}

double ankleTorqueObjective(const Vec6& f_net, const Vec3& p, const FootContact feet[2], const Vec3 foot_zmp[2],
                            double roll_weight, double pitch_weight, double smoothing) {
  GeneralDistributor::Options o;
  o.roll_weight = roll_weight;
  o.pitch_weight = pitch_weight;
  o.smoothing = smoothing;
  o.even_weight = 0.0;
  o.tie_weight = 0.0;
  const optimise::FootZmpProblem pb = makeProblem(f_net, p, feet, o);
  const double x[4] = {foot_zmp[0].x(), foot_zmp[0].y(), foot_zmp[1].x(), foot_zmp[1].y()};
  return pb.objective(x) * f_net(5);
}

}  // namespace mrac
