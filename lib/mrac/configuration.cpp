#include "mrac/configuration.hpp"

#include <cmath>

namespace mrac {

Pose basePose(const Eigen::Ref<const VecX>& q) { return Pose(quatToRot(q(3), q(4), q(5), q(6)), q.head<3>()); }

void setBasePose(const Pose& X_WB, Eigen::Ref<VecX> q) {
  q.head<3>() = X_WB.p;
  Eigen::Quaterniond quat(X_WB.R);
  quat.normalize();
  if (quat.w() < 0) quat.coeffs() *= -1.0;
  q(3) = quat.w();
  q(4) = quat.x();
  q(5) = quat.y();
  q(6) = quat.z();
}

VecX neutralConfiguration(const Model& model) {
  VecX q = VecX::Zero(model.nq);
  q(3) = 1.0;
  for (int j = 0; j < model.nj; ++j) q(model.jointQ(j)) = std::min(std::max(0.0, model.lower[j]), model.upper[j]);
  return q;
}

void integrate(const Model& model, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, double dt,
               Eigen::Ref<VecX> q_out) {
  const Pose X = basePose(q) * exp6(v.head<6>() * dt);
  q_out.tail(model.nj) = q.tail(model.nj) + v.tail(model.nj) * dt;
  setBasePose(X, q_out);
}

VecX randomConfiguration(const Model& model, std::mt19937& rng, double base_radius) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  VecX q(model.nq);
  q.head<3>() = Vec3(u(rng), u(rng), u(rng)) * base_radius;
  Eigen::Vector4d quat(n(rng), n(rng), n(rng), n(rng));
  quat.normalize();
  q.segment<4>(3) = quat;
  for (int j = 0; j < model.nj; ++j) {
    const double lo = model.bounded[j] ? model.lower[j] : -M_PI;
    const double hi = model.bounded[j] ? model.upper[j] : M_PI;
    q(model.jointQ(j)) = lo + (hi - lo) * 0.5 * (u(rng) + 1.0);
  }
  return q;
}

}  // namespace mrac
