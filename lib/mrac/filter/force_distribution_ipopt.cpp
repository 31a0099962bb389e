// Internal: the Ipopt problem of force_distribution_optimal.hpp. The only file that sees Ipopt.
#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpTNLP.hpp>
#include <cmath>
#include <mutex>

#include "mrac/filter/force_distribution_optimal.hpp"

namespace mrac {

namespace {

struct Problem {
  Vec6 f_net;
  Vec3 p;
  const FootContact* feet = nullptr;
  GeneralDistributor::Options opt;
  Vec2 u_perp;  // unit, perpendicular to the ankle line
  // Sole half-planes n·x <= d per foot.
  std::array<Vec2, 2 * ConvexPolygon::kMaxVertices> n;
  std::array<double, 2 * ConvexPolygon::kMaxVertices> d;
  int edges[2] = {0, 0};

  void setup() {
    int k = 0;
    for (int s = 0; s < 2; ++s) {
      const ConvexPolygon& poly = feet[s].sole_polygon;
      edges[s] = poly.size();
      for (int i = 0; i < poly.size(); ++i, ++k) {
        const Vec2 e = poly.vertex((i + 1) % poly.size()) - poly.vertex(i);
        n[k] = Vec2(e.y(), -e.x()).normalized();
        d[k] = n[k].dot(poly.vertex(i));
      }
    }
    const Vec2 line = (feet[1].ankle.p - feet[0].ankle.p).head<2>();
    u_perp = Vec2(-line.y(), line.x()).normalized();
  }

  double objective(const double* x) const {
    const Vec2 pR(x[0], x[1]), pL(x[2], x[3]);
    const Vec2 p2 = p.head<2>();
    const double e2 = opt.distance_eps * opt.distance_eps;
    const double dR = std::sqrt((pR - p2).squaredNorm() + e2), dL = std::sqrt((pL - p2).squaredNorm() + e2);
    const double eta[2] = {dL / (dR + dL), dR / (dR + dL)};
    const Vec3 f = f_net.tail<3>();
    const double n_z = verticalMomentAbout(f_net, p);
    double J = 0;
    const Vec2 pk[2] = {pR, pL};
    for (int s = 0; s < 2; ++s) {
      const Vec3 z(pk[s].x(), pk[s].y(), 0.0);
      const Vec3 nA = feet[s].ankle.R.transpose() * ((z - feet[s].ankle.p).cross(eta[s] * f) + Vec3(0, 0, eta[s] * n_z));
      J += opt.roll_weight * nA.x() * nA.x() + opt.pitch_weight * nA.y() * nA.y();
    }
    const double t = (pR - pL).dot(u_perp);
    // Scaled by 1/f_z² (torques become lever arms in metres): well-conditioned for Ipopt's tolerances.
    return J / (f.z() * f.z()) + opt.tie_weight * t * t;
  }
};

class Nlp : public Ipopt::TNLP {
 public:
  Problem* pb = nullptr;
  double x0[4] = {0, 0, 0, 0};
  double xs[4] = {0, 0, 0, 0};
  bool ok = false;
  int iterations = 0;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 4;
    m = 2 + pb->edges[0] + pb->edges[1];
    nnz_jac = 4 + 4 + 2 * (pb->edges[0] + pb->edges[1]);
    nnz_h = 0;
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
    gl[1] = -1e19;        // between
    gu[1] = 0.0;
    for (int k = 2; k < m; ++k) {
      gl[k] = -1e19;
      gu[k] = pb->d[k - 2];
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (int i = 0; i < 4; ++i) x[i] = x0[i];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = pb->objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    double xx[4];
    for (int i = 0; i < n; ++i) xx[i] = x[i];
    const double h = 1e-7;
    for (int i = 0; i < n; ++i) {
      xx[i] = x[i] + h;
      const double fp = pb->objective(xx);
      xx[i] = x[i] - h;
      const double fm = pb->objective(xx);
      xx[i] = x[i];
      g[i] = (fp - fm) / (2 * h);
    }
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
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number, Ipopt::Index, const Ipopt::Number*, bool,
              Ipopt::Index, Ipopt::Index*, Ipopt::Index*, Ipopt::Number*) override {
    return false;  // limited-memory quasi-Newton
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities*) override {
    ok = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    iterations = ip_data ? ip_data->iter_count() : 0;
    for (int i = 0; i < 4; ++i) xs[i] = x[i];
  }
};

}  // namespace

struct GeneralDistributor::Impl {
  Options opt;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<Nlp> nlp;
  Problem pb;
  bool warm = false;
  bool solved_once = false;
  double last[4] = {0, 0, 0, 0};
  int iterations = 0;
};

GeneralDistributor::GeneralDistributor(const Options& o) : impl_(std::make_unique<Impl>()) {
  static std::mutex init_mutex;
  std::lock_guard<std::mutex> lock(init_mutex);
  impl_->opt = o;
  impl_->app = IpoptApplicationFactory();
  auto opts = impl_->app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetStringValue("hessian_approximation", "limited-memory");
  opts->SetNumericValue("tol", o.tolerance);
  opts->SetNumericValue("acceptable_tol", 1e-9);
  opts->SetIntegerValue("max_iter", o.max_iterations);
  opts->SetStringValue("mu_strategy", "adaptive");
  // MUMPS on a 4-variable problem: skip the graph-partitioning ordering and scaling analysis
  opts->SetIntegerValue("mumps_pivot_order", 0);
  opts->SetIntegerValue("mumps_scaling", 0);
  impl_->app->Initialize();
  impl_->nlp = new Nlp();
}

GeneralDistributor::~GeneralDistributor() = default;

void GeneralDistributor::resetWarmStart() { impl_->warm = false; }
int GeneralDistributor::lastIterations() const { return impl_->iterations; }
const GeneralDistributor::Options& GeneralDistributor::options() const { return impl_->opt; }

bool GeneralDistributor::solve(const Vec6& f_net, const Vec3& p, const FootContact feet[2], Distribution& out) {
  Impl& I = *impl_;
  I.pb.f_net = f_net;
  I.pb.p = p;
  I.pb.feet = feet;
  I.pb.opt = I.opt;
  I.pb.setup();
  Nlp& nlp = *I.nlp;
  nlp.pb = &I.pb;
  if (I.warm) {
    for (int i = 0; i < 4; ++i) nlp.x0[i] = I.last[i];
  } else {
    // Cold start: the sole centres.
    for (int s = 0; s < 2; ++s) {
      const Vec2 c = feet[s].sole_polygon.centroid();
      nlp.x0[2 * s] = c.x();
      nlp.x0[2 * s + 1] = c.y();
    }
  }
  nlp.ok = false;
  // The problem structure never changes: after the first solve Ipopt re-uses its algorithm objects
  // (and MUMPS' instance, whose set-up dominates the cost of a problem this small).
  // Debian's Ipopt uses sequential MUMPS, whose fake-MPI layer keeps global state: one solve at a time
  // across threads (batch workers).
  static std::mutex mumps_mutex;
  std::lock_guard<std::mutex> lock(mumps_mutex);
  const Ipopt::ApplicationReturnStatus st = I.solved_once ? I.app->ReOptimizeTNLP(I.nlp) : I.app->OptimizeTNLP(I.nlp);
  I.solved_once = true;
  (void)st;
  // A "successful" return with a non-finite point (NaN from a degenerate problem) is a failure too:
  // the caller falls back to the geometric split and says so in the step's status.
  if (!nlp.ok || !std::isfinite(nlp.xs[0]) || !std::isfinite(nlp.xs[1]) || !std::isfinite(nlp.xs[2]) || !std::isfinite(nlp.xs[3])) {
    I.warm = false;
    return false;
  }
  I.iterations = nlp.iterations;
  for (int i = 0; i < 4; ++i) I.last[i] = nlp.xs[i];
  I.warm = true;
  const Vec3 zmp[2] = {Vec3(nlp.xs[0], nlp.xs[1], 0.0), Vec3(nlp.xs[2], nlp.xs[3], 0.0)};
  splitByDistance(f_net, p, feet, zmp, out);
  out.status = DistributionStatus::Optimised;
  return true;
}

double ankleTorqueObjective(const Vec6& f_net, const Vec3& p, const FootContact feet[2], const Vec3 foot_zmp[2],
                            double roll_weight, double pitch_weight) {
  Problem pb;
  pb.f_net = f_net;
  pb.p = p;
  pb.feet = feet;
  pb.opt.roll_weight = roll_weight;
  pb.opt.pitch_weight = pitch_weight;
  pb.opt.tie_weight = 0.0;
  pb.setup();
  const double x[4] = {foot_zmp[0].x(), foot_zmp[0].y(), foot_zmp[1].x(), foot_zmp[1].y()};
  return pb.objective(x);
}

}  // namespace mrac
