#include "mrac/filter/torso_motion.hpp"

namespace mrac {

TorsoMotion torsoFromBase(const Pose& X, const Vec6& v, const Vec6& a) {
  TorsoMotion m;
  m.X = X;
  const Vec3 w = v.head<3>(), vl = v.tail<3>();
  m.xd.head<3>() = X.R * w;
  m.xd.tail<3>() = X.R * vl;
  m.xdd.head<3>() = X.R * a.head<3>();
  m.xdd.tail<3>() = X.R * (a.tail<3>() + w.cross(vl));
  return m;
}

Vec6 baseAccelerationFromWorld(const Pose& X, const Vec6& v, const Vec6& xdd) {
  Vec6 a;
  const Vec3 w = v.head<3>(), vl = v.tail<3>();
  a.head<3>() = X.R.transpose() * xdd.head<3>();
  a.tail<3>() = X.R.transpose() * xdd.tail<3>() - w.cross(vl);
  return a;
}

void integrateTorso(TorsoMotion& m, double dt) {
  m.xd += m.xdd * dt;
  m.X.R = exp3(m.xd.head<3>() * dt) * m.X.R;
  m.X.p += m.xd.tail<3>() * dt;
}

Vec6 torsoError(const Pose& c, const Pose& t) {
  Vec6 e;
  e.head<3>() = 0.5 * (c.R.col(0).cross(t.R.col(0)) + c.R.col(1).cross(t.R.col(1)) + c.R.col(2).cross(t.R.col(2)));
  e.tail<3>() = t.p - c.p;
  return e;
}

}  // namespace mrac
