#include "mrac/filter/yaw_friction.hpp"

#include <algorithm>
#include <cmath>

namespace mrac {

SupportRectangle inscribedRectangle(const ConvexPolygon& polygon, const Mat3& stance_R) {
  SupportRectangle r;
  r.R = stance_R.topLeftCorner<2, 2>();
  if (polygon.size() < 3) return r;
  Vec2 lo = Vec2::Constant(INFINITY), hi = Vec2::Constant(-INFINITY);
  for (int i = 0; i < polygon.size(); ++i) {
    const Vec2 s = r.R.transpose() * polygon.vertex(i);
    lo = lo.cwiseMin(s);
    hi = hi.cwiseMax(s);
  }
  const Vec2 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  r.centre = r.R * c;
  auto inside = [&](double k) {
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        if (!polygon.contains(r.R * (c + Vec2(sx * k * h.x(), sy * k * h.y())), 1e-12)) return false;
    return true;
  };
  double a = 0.0, b = 1.0;
  if (!inside(1.0))
    for (int it = 0; it < 40; ++it) {
      const double m = 0.5 * (a + b);
      (inside(m) ? a : b) = m;
    }
  else
    a = 1.0;
  r.half_x = a * h.x();
  r.half_y = a * h.y();
  return r;
}

YawInterval yawMomentInterval(const SupportRectangle& rect, const Vec3& f, const Vec3& p, double mu) {
  // Stance frame, moments about the rectangle's centre c: τ = (p − c) × f + n_z e_z (p − c horizontal).
  const Vec2 d = rect.R.transpose() * (p.head<2>() - rect.centre);
  const Vec2 fs = rect.R.transpose() * f.head<2>();
  const double fz = f.z(), X = rect.half_x, Y = rect.half_y;
  const double tx = d.y() * fz, ty = -d.x() * fz;
  const double lever = d.x() * fs.y() - d.y() * fs.x();  // τ_z − n_z
  const double tmin = -mu * (X + Y) * fz + std::abs(Y * fs.x() - mu * tx) + std::abs(X * fs.y() - mu * ty);
  const double tmax = mu * (X + Y) * fz - std::abs(Y * fs.x() + mu * tx) - std::abs(X * fs.y() + mu * ty);
  const double tol = 1e-12 * (1.0 + std::abs(fz));
  const bool carried = fz > 0 && std::abs(tx) <= Y * fz + tol && std::abs(ty) <= X * fz + tol &&
                       std::abs(fs.x()) <= mu * fz + tol && std::abs(fs.y()) <= mu * fz + tol;
  return {tmin - lever, tmax - lever, carried};
}

}  // namespace mrac
