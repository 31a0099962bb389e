#include "mrac/spatial.hpp"

#include <algorithm>
#include <cmath>

namespace mrac {

Mat3 quatToRot(double w, double x, double y, double z) {
  return Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
}

Mat3 rpyToRot(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Mat3 exp3(const Vec3& w) {
  const double t = w.norm();
  if (t < 1e-12) return Mat3::Identity() + skew(w);
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

Vec3 log3Large(const Mat3& R, const Vec3& s, double c) {
  const double sn = 0.5 * s.norm();
  const double theta = std::atan2(sn, c);
  if (c > -0.9) return 0.5 * (theta / sn) * s;
  // Near π the antisymmetric part vanishes: the axis from the symmetric part, R + Rᵀ − 2c I = 2(1 − c) a aᵀ,
  // its largest diagonal entry first, the sign from sin θ a.
  const Mat3 S = 0.5 * (R + R.transpose()) - c * Mat3::Identity();  // (1 − c) a aᵀ
  int i = 0;
  S.diagonal().maxCoeff(&i);
  Vec3 a = S.col(i) / std::sqrt(std::max(S(i, i), 0.0) * (1.0 - c));
  if (a.dot(s) < 0) a = -a;
  return theta * a.normalized();
}

// Left Jacobian of SO(3): V(ω) with p = V v for the screw motion exp([ω; v]).
static Mat3 leftJacobianSO3(const Vec3& w) {
  const double t = w.norm();
  const Mat3 W = skew(w);
  if (t < 1e-6) return Mat3::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = t * t;
  return Mat3::Identity() + (1.0 - std::cos(t)) / t2 * W + (t - std::sin(t)) / (t2 * t) * W * W;
}

Pose exp6(const Vec6& twist) {
  const Vec3 w = twist.head<3>(), v = twist.tail<3>();
  return Pose(exp3(w), leftJacobianSO3(w) * v);
}

Vec6 log6(const Pose& X) {
  Vec6 out;
  const Vec3 w = log3(X.R);
  out.head<3>() = w;
  out.tail<3>() = leftJacobianSO3(w).inverse() * X.p;
  return out;
}

}  // namespace mrac
