#include "mrac/filter/zmp_preview.hpp"

#include <cmath>
#include <stdexcept>

#include "mrac/com.hpp"
#include "mrac/configuration.hpp"
#include "mrac/ik/double_support.hpp"

namespace mrac {

double comPerTorsoDisplacement(const Robot& robot) {
  const Model& m = robot.model;
  Data data(m);
  ik::DoubleSupport ds(robot, robot.standing_q);
  const Pose X0 = basePose(robot.standing_q);
  constexpr double h = 0.01;
  double rho = 0;
  for (int axis = 0; axis < 2; ++axis) {
    Vec3 c[2];
    double base[2];
    for (int s = 0; s < 2; ++s) {
      VecX q = robot.standing_q;
      Pose X = X0;
      X.p(axis) += s == 0 ? h : -h;
      ds.solve(X, q);
      c[s] = centerOfMass(m, data, q);
      base[s] = basePose(q).p(axis);  // where the base went (legs < 6 DoF may not reach the target)
    }
    const double moved = base[0] - base[1];
    rho += moved > 1e-6 ? (c[0](axis) - c[1](axis)) / moved : 1.0;
  }
  rho *= 0.5;
  return rho > 0.05 && rho <= 1.5 ? rho : 1.0;
}

Vec2 zmpCorrection(const ConvexPolygon& target, const Vec2& zmp, bool supported) {
  if (!supported || !zmp.allFinite() || target.signedDistance(zmp) <= 0) return Vec2::Zero();
  return target.project(zmp) - zmp;
}

TorsoPreview planTorsoPreview(const Robot& robot, const std::vector<Vec2>& zmp, const std::vector<char>& supported,
                              const ConvexPolygon& support_shrunk, double ground_z, double dt,
                              const ZmpPreviewOptions& options) {
  if (zmp.size() != supported.size())
    throw std::invalid_argument("planTorsoPreview: " + std::to_string(zmp.size()) + " ZMPs but " +
                                std::to_string(supported.size()) + " support flags");
  if (!(options.margin >= 0) || !std::isfinite(options.margin))
    throw std::invalid_argument("planTorsoPreview: the margin must be non-negative");
  const ConvexPolygon target = support_shrunk.shrunk(options.margin);
  std::vector<Vec2> d(zmp.size());
  for (size_t k = 0; k < zmp.size(); ++k) d[k] = zmpCorrection(target, zmp[k], supported[k] != 0);
  return planTorsoPreview(robot, d, ground_z, dt, options);
}

TorsoPreview planTorsoPreview(const Robot& robot, const std::vector<Vec2>& d, double ground_z, double dt,
                              const ZmpPreviewOptions& options) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("planTorsoPreview: dt must be positive");
  TorsoPreview out;
  const int n = static_cast<int>(d.size());
  out.p.assign(n, Vec3::Zero());
  out.v.assign(n, Vec3::Zero());
  out.a.assign(n, Vec3::Zero());
  if (n == 0) return out;
  Data data(robot.model);
  out.com_height = centerOfMass(robot.model, data, robot.standing_q).z() - ground_z;
  out.rho = comPerTorsoDisplacement(robot);
  if (!(out.com_height > 0)) return out;  // nothing to stand on: no preview
  for (int k = 0; k < n; ++k) {
    if (d[k].isZero(0)) continue;
    out.max_correction = std::max(out.max_correction, d[k].norm());
    ++out.steps_corrected;
  }
  if (out.steps_corrected == 0) return out;

  // (1 + 2λ) c_k − λ (c_{k−1} + c_{k+1}) = d_k, λ = T²/Δt²: Thomas algorithm, both axes at once.
  const double lambda = out.com_height / options.gravity / (dt * dt);
  const double diag = 1 + 2 * lambda, off = -lambda;
  std::vector<double> cp(n);
  std::vector<Vec2> dp(n);
  cp[0] = off / diag;
  dp[0] = d[0] / diag;
  for (int k = 1; k < n; ++k) {
    const double den = diag - off * cp[k - 1];
    cp[k] = off / den;
    dp[k] = (d[k] - off * dp[k - 1]) / den;
  }
  std::vector<Vec2> c(n);
  c[n - 1] = dp[n - 1];
  for (int k = n - 2; k >= 0; --k) c[k] = dp[k] - cp[k] * c[k + 1];

  auto at = [&](int k) { return k < 0 || k >= n ? Vec2(Vec2::Zero()) : c[k]; };
  for (int k = 0; k < n; ++k) {
    const Vec2 pk = c[k] / out.rho;
    const Vec2 vk = (at(k + 1) - at(k - 1)) / (2 * dt * out.rho);
    const Vec2 ak = (at(k + 1) - 2 * c[k] + at(k - 1)) / (dt * dt * out.rho);
    out.p[k] = Vec3(pk.x(), pk.y(), 0);
    out.v[k] = Vec3(vk.x(), vk.y(), 0);
    out.a[k] = Vec3(ak.x(), ak.y(), 0);
    out.max_offset = std::max(out.max_offset, pk.norm());
  }
  return out;
}

}  // namespace mrac
