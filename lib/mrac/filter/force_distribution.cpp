#include "mrac/filter/force_distribution.hpp"

#include <cmath>

namespace mrac {

const char* distributionStatusName(DistributionStatus s) {
  switch (s) {
    case DistributionStatus::Geometric: return "geometric";
    case DistributionStatus::Optimised: return "optimised";
    case DistributionStatus::SingleFoot: return "single_foot";
    case DistributionStatus::GeometricClamped: return "geometric_clamped";
    case DistributionStatus::OptimiserFailed: return "optimiser_failed";
    case DistributionStatus::NoContact: return "no_contact";
  }
  return "?";
}

Vec6 FootWrench::wrench_world() const {
  Vec6 w;
  w.head<3>() = zmp.cross(force) + Vec3(0, 0, moment_z);
  w.tail<3>() = force;
  return w;
}

double FootWrench::friction_ratio() const { return force.z() > 0 ? std::hypot(force.x(), force.y()) / force.z() : 0.0; }

double verticalMomentAbout(const Vec6& f_net, const Vec3& p) {
  return (f_net.head<3>() - p.cross(Vec3(f_net.tail<3>()))).z();
}

namespace {
void footFromEta(const Vec6& f_net, double n_z, const FootContact& c, const Vec3& zmp, double eta, FootWrench& w) {
  w.eta = eta;
  w.zmp = zmp;
  w.force = eta * f_net.tail<3>();
  w.moment_z = eta * n_z;
  // (37, 38): ankle moment in the ankle frame.
  const Mat3 R_AW = c.ankle.R.transpose();
  w.ankle_moment = R_AW * ((zmp - c.ankle.p).cross(w.force) + Vec3(0, 0, w.moment_z));
}

// Heading frame of the feet: yaw of the mean sole x axis.
Mat3 headingFrame(const FootContact feet[2]) {
  const Vec3 x = feet[0].sole.R.col(0) + feet[1].sole.R.col(0);
  const double yaw = std::atan2(x.y(), x.x());
  return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
}
}  // namespace

void splitByDistance(const Vec6& f_net, const Vec3& p, const FootContact feet[2], const Vec3 foot_zmp[2],
                     Distribution& out) {
  const double n_z = verticalMomentAbout(f_net, p);
  const double dR = (foot_zmp[0] - p).norm(), dL = (foot_zmp[1] - p).norm();
  const double etaR = dR + dL > 0 ? dL / (dR + dL) : 0.5;
  footFromEta(f_net, n_z, feet[0], foot_zmp[0], etaR, out.foot[0]);
  footFromEta(f_net, n_z, feet[1], foot_zmp[1], 1.0 - etaR, out.foot[1]);
}

void keepMinimumShare(const Vec6& f_net, const Vec3& p, const FootContact feet[2], double share, Distribution& out) {
  out.share_raised = false;
  if (!(share > 0) || !feet[0].in_contact || !feet[1].in_contact) return;
  const double total = out.foot[0].force.z() + out.foot[1].force.z();
  if (!(total > 0)) return;
  const int b = out.foot[0].force.z() <= out.foot[1].force.z() ? 0 : 1, a = 1 - b;
  if (out.foot[b].force.z() >= share * total) return;
  const Vec2 p2 = p.head<2>();
  const Vec2 pb = feet[b].sole_polygon.project(p2);
  if ((pb - p2).norm() < 1e-9 || !feet[a].sole_polygon.contains(p2, 1e-9)) return;
  double lambda = share / (1 - share);
  if (!feet[a].sole_polygon.contains(p2 + lambda * (p2 - pb), 1e-9)) {
    double lo = 0, hi = lambda;  // on sole A at lo, off at hi: the interval of λ on sole A is convex
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      (feet[a].sole_polygon.contains(p2 + mid * (p2 - pb), 1e-9) ? lo : hi) = mid;
    }
    lambda = lo;
  }
  const double eta_b = lambda / (1 + lambda);
  if (eta_b * total <= out.foot[b].force.z()) return;
  const Vec2 pa = p2 + lambda * (p2 - pb);
  const double n_z = verticalMomentAbout(f_net, p);
  footFromEta(f_net, n_z, feet[a], Vec3(pa.x(), pa.y(), p.z()), 1 - eta_b, out.foot[a]);
  footFromEta(f_net, n_z, feet[b], Vec3(pb.x(), pb.y(), p.z()), eta_b, out.foot[b]);
  out.share_raised = true;
}

bool feetSideBySide(const FootContact feet[2], double tol, double yaw_tol) {
  const Mat3 H = headingFrame(feet);
  const Vec3 d = H.transpose() * (feet[1].ankle.p - feet[0].ankle.p);
  const double yawR = std::atan2(feet[0].sole.R(1, 0), feet[0].sole.R(0, 0));
  const double yawL = std::atan2(feet[1].sole.R(1, 0), feet[1].sole.R(0, 0));
  return std::abs(d.x()) <= tol && std::abs(std::remainder(yawR - yawL, 2 * M_PI)) <= yaw_tol;
}

void distributeGeometric(const Vec6& f_net, const Vec3& p, const FootContact feet[2], Distribution& out) {
  out.foot[0] = FootWrench();
  out.foot[1] = FootWrench();
  const bool cR = feet[0].in_contact, cL = feet[1].in_contact;
  if (!cR && !cL) {
    out.status = DistributionStatus::NoContact;
    return;
  }
  const double n_z = verticalMomentAbout(f_net, p);
  // One foot carries everything at the net ZMP, clamped onto its sole (then the wrench sum is
  // approximate: status geometric_clamped).
  auto single = [&](int k) {
    const Vec2 c = feet[k].sole_polygon.project(p.head<2>());
    const bool inside = (c - p.head<2>()).norm() <= 1e-9;
    footFromEta(f_net, n_z, feet[k], inside ? p : Vec3(c.x(), c.y(), p.z()), 1.0, out.foot[k]);
    out.status = inside ? DistributionStatus::SingleFoot : DistributionStatus::GeometricClamped;
  };
  if (cR != cL) {
    single(cR ? 0 : 1);
    return;
  }
  // (40, 41) for feet at any yaw: foot k's ZMP is on its roll-free line, where the ankle moment about
  // the foot's own x axis x_k vanishes: (p_k − p_A,k)·y_k = −z_A,k f·y_k / f_z (y_k = e_z × x_k, z_A,k
  // the ankle's height above the ground), and on the line through the net ZMP across the feet's mean
  // heading (p + s u, u the heading frame's y). For parallel feet y_k = u: the paper's equations. The
  // foot wrenches sum to the net wrench exactly (the three ZMPs are collinear) at every yaw.
  const Mat3 H = headingFrame(feet);
  const Vec3 f = f_net.tail<3>(), u = H.col(1);
  Vec3 zmp[2];
  bool clamped = false;
  for (int k = 0; k < 2; ++k) {
    const Vec3& a = feet[k].ankle.p;
    const Vec3 xk = feet[k].sole.R.col(0);
    const Vec3 yk = Vec3(-xk.y(), xk.x(), 0).normalized();
    const double offset = -(a.z() - p.z()) * f.dot(yk) / f.z();
    const double uy = u.dot(yk);  // cos(half the yaw difference); near 0 only for feet across each other
    const double s = std::abs(uy) > 1e-6 ? (offset - (p - a).dot(yk)) / uy : 0.0;
    zmp[k] = p + s * u;
    zmp[k].z() = p.z();
    // Onto the sole first, so that the test below sees the foot ZMPs that are used.
    if (!feet[k].sole_polygon.contains(zmp[k].head<2>(), 1e-9)) {
      const Vec2 c = feet[k].sole_polygon.project(zmp[k].head<2>());
      zmp[k] = Vec3(c.x(), c.y(), p.z());
      clamped = true;
    }
  }
  // The net ZMP must lie between the foot ZMPs; otherwise the foot beyond which it lies carries everything.
  const Vec2 p2 = p.head<2>();
  const double t = (p2 - zmp[0].head<2>()).dot(zmp[1].head<2>() - zmp[0].head<2>()) /
                   std::max(1e-12, (zmp[1].head<2>() - zmp[0].head<2>()).squaredNorm());
  if (t <= 0.0 || t >= 1.0) {
    single(t <= 0.0 ? 0 : 1);
    return;
  }
  splitByDistance(f_net, p, feet, zmp, out);
  out.status = clamped ? DistributionStatus::GeometricClamped : DistributionStatus::Geometric;
}

}  // namespace mrac
