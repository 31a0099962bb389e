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

namespace {
// Caron's interval of foot k's vertical moment about its ZMP zk for the tangential force ft (world) and
// normal force fz, with a tolerance on the friction and ZMP tests (the crossings below are computed).
bool footInterval(const SupportRectangle& r, const Vec2& ft, double fz, const Vec3& zk, double mu, double& lo,
                  double& hi) {
  const YawInterval I = yawMomentInterval(r, Vec3(ft.x(), ft.y(), fz), zk, mu);
  const Vec2 fs = r.R.transpose() * ft;
  const Vec2 d = r.R.transpose() * (zk.head<2>() - r.centre);
  const double tol = 1e-9 * (1.0 + fz);
  lo = I.lo;
  hi = I.hi;
  return fz > 0 && std::abs(d.y()) <= r.half_y + 1e-9 && std::abs(d.x()) <= r.half_x + 1e-9 &&
         std::abs(fs.x()) <= mu * fz + tol && std::abs(fs.y()) <= mu * fz + tol;
}

double lever(const Vec3& zk, const Vec3& p, const Vec2& f) {
  const Vec2 d = zk.head<2>() - p.head<2>();
  return d.x() * f.y() - d.y() * f.x();
}

// The net interval about p for the right foot's tangential force fR (the left takes f_xy − fR); false
// when that split is not feasible.
bool netInterval(const SupportRectangle rect[2], const double fz[2], const Vec3 zmp[2], const Vec2& f_xy, const Vec3& p,
                 double mu, const Vec2& fR, double& lo, double& hi) {
  lo = hi = 0.0;
  const Vec2 f[2] = {fR, f_xy - fR};
  for (int k = 0; k < 2; ++k) {
    if (!(fz[k] > 0)) {
      if (f[k].norm() > 1e-9 * (1.0 + std::abs(fz[1 - k]))) return false;
      continue;
    }
    double l, h;
    if (!footInterval(rect[k], f[k], fz[k], zmp[k], mu, l, h)) return false;
    const double m = lever(zmp[k], p, f[k]);
    lo += l + m;
    hi += h + m;
  }
  return true;
}
}  // namespace

TwoFootYaw twoFootYawInterval(const SupportRectangle rect[2], const double fz[2], const Vec3 zmp[2], const Vec2& f_xy,
                              const Vec3& p, double mu) {
  TwoFootYaw out;
  const bool loaded[2] = {fz[0] > 0, fz[1] > 0};
  if (!loaded[0] || !loaded[1]) {  // one foot (or none) carries everything: a single point of f_R
    if (!loaded[0] && !loaded[1]) return out;
    const Vec2 fR = loaded[0] ? f_xy : Vec2::Zero();
    out.carried = netInterval(rect, fz, zmp, f_xy, p, mu, fR, out.lo, out.hi);
    out.f_lo = out.f_hi = fR;
    return out;
  }
  // Lines a·f_R = b: each foot's four friction faces and the kinks of its two bounds (Y f_s,x ± μ τ_x = 0,
  // X f_s,y ± μ τ_y = 0), in the right foot's tangential force (for the left foot f_L = f_xy − f_R).
  Vec2 a[16];
  double b[16];
  int n = 0;
  for (int k = 0; k < 2; ++k) {
    const SupportRectangle& r = rect[k];
    const Vec2 d = r.R.transpose() * (zmp[k].head<2>() - r.centre);
    const double tx = d.y() * fz[k], ty = -d.x() * fz[k];
    const double sgn = k == 0 ? 1.0 : -1.0;  // f_k = sgn f_R + (k == 1) f_xy
    for (int j = 0; j < 2; ++j) {
      const Vec2 axis = r.R.col(j);
      const double half = j == 0 ? r.half_y : r.half_x;  // Y for f_s,x, X for f_s,y
      const double tau = j == 0 ? tx : ty;
      const double offset = k == 1 ? axis.dot(f_xy) : 0.0;  // axis·f_k = sgn axis·f_R + offset
      const double values[4] = {mu * fz[k], -mu * fz[k], half > 0 ? mu * tau / half : 0.0,
                                half > 0 ? -mu * tau / half : 0.0};
      for (double v : values) {
        a[n] = sgn * axis;
        b[n] = v - offset;
        ++n;
      }
    }
  }
  double best_lo = INFINITY, best_hi = -INFINITY;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double det = a[i].x() * a[j].y() - a[i].y() * a[j].x();
      if (std::abs(det) < 1e-12) continue;
      const Vec2 fR((b[i] * a[j].y() - a[i].y() * b[j]) / det, (a[i].x() * b[j] - b[i] * a[j].x()) / det);
      double lo, hi;
      if (!netInterval(rect, fz, zmp, f_xy, p, mu, fR, lo, hi)) continue;
      if (lo < best_lo) best_lo = lo, out.f_lo = fR;
      if (hi > best_hi) best_hi = hi, out.f_hi = fR;
    }
  out.carried = best_lo <= best_hi;
  out.lo = out.carried ? best_lo : 0.0;
  out.hi = out.carried ? best_hi : 0.0;
  return out;
}

bool assignYawMoment(const Vec6& f_net, const Vec3& p, const SupportRectangle rect[2], double mu,
                     const FootContact feet[2], Distribution& d) {
  const double fz[2] = {d.foot[0].force.z(), d.foot[1].force.z()};
  if (!(fz[0] > 0) || !(fz[1] > 0)) return false;
  const Vec3 zmp[2] = {d.foot[0].zmp, d.foot[1].zmp};
  const Vec2 f_xy = f_net.segment<2>(3);
  const double n_z = verticalMomentAbout(f_net, p);
  const Vec2 f0 = d.foot[0].force.head<2>();
  // Already within each foot's friction: the paper's split stays.
  bool fits = true;
  for (int k = 0; k < 2; ++k) {
    double lo, hi;
    fits = fits && footInterval(rect[k], d.foot[k].force.head<2>(), fz[k], zmp[k], mu, lo, hi) &&
           d.foot[k].moment_z >= lo - 1e-9 && d.foot[k].moment_z <= hi + 1e-9;
  }
  if (fits) return false;
  const TwoFootYaw T = twoFootYawInterval(rect, fz, zmp, f_xy, p, mu);
  const double tol = 1e-9 * (1.0 + std::abs(n_z));
  if (!T.carried || n_z < T.lo - tol || n_z > T.hi + tol) return false;
  auto ok = [&](const Vec2& fR) {
    double lo, hi;
    return netInterval(rect, fz, zmp, f_xy, p, mu, fR, lo, hi) && lo <= n_z + tol && n_z <= hi + tol;
  };
  // A split that carries n_z: an extreme's, else where the segment between them first reaches n_z with
  // its upper bound (hi concave along it, hi(f_lo) < n_z ≤ T.hi = hi(f_hi): a monotone bisection; there
  // lo ≤ hi = n_z, lo being convex with lo(f_lo) = T.lo ≤ n_z).
  Vec2 end;
  if (ok(T.f_hi) && (n_z >= 0.5 * (T.lo + T.hi) || !ok(T.f_lo))) {
    end = T.f_hi;
  } else if (ok(T.f_lo)) {
    end = T.f_lo;
  } else {
    auto reaches = [&](double s) {
      double lo, hi;
      return netInterval(rect, fz, zmp, f_xy, p, mu, T.f_lo + s * (T.f_hi - T.f_lo), lo, hi) && hi >= n_z - tol;
    };
    double s0 = 0.0, s1 = 1.0;
    for (int it = 0; it < 60; ++it) {
      const double m = 0.5 * (s0 + s1);
      (reaches(m) ? s1 : s0) = m;
    }
    end = T.f_lo + s1 * (T.f_hi - T.f_lo);
    if (!ok(end)) return false;
  }
  Vec2 fR = end;
  if (!ok(f0)) {  // the least move from the η split along the line to `end` (the set is convex)
    double s0 = 0.0, s1 = 1.0;
    for (int it = 0; it < 50; ++it) {
      const double m = 0.5 * (s0 + s1);
      (ok(f0 + m * (end - f0)) ? s1 : s0) = m;
    }
    fR = f0 + s1 * (end - f0);
  } else {
    fR = f0;
  }
  const Vec2 f[2] = {fR, f_xy - fR};
  double lo[2], hi[2], need = n_z;
  for (int k = 0; k < 2; ++k) {
    footInterval(rect[k], f[k], fz[k], zmp[k], mu, lo[k], hi[k]);
    need -= lever(zmp[k], p, f[k]);
  }
  const double span = (hi[0] - lo[0]) + (hi[1] - lo[1]);
  // Not clamped to [0, 1]: ok() accepted n_z within its tolerance of the interval, and the moments must
  // sum to the net one exactly (a foot then exceeds its bound by at most that tolerance).
  const double lambda = span > 0 ? (need - lo[0] - lo[1]) / span : 0.5;
  for (int k = 0; k < 2; ++k) {
    FootWrench& w = d.foot[k];
    w.force.x() = f[k].x();
    w.force.y() = f[k].y();
    w.moment_z = lo[k] + lambda * (hi[k] - lo[k]);
    w.ankle_moment = feet[k].ankle.R.transpose() * ((w.zmp - feet[k].ankle.p).cross(w.force) + Vec3(0, 0, w.moment_z));
  }
  d.yaw_assigned = true;
  return true;
}

}  // namespace mrac
