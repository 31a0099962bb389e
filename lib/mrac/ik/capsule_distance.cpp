#include "mrac/ik/capsule_distance.hpp"

#include <algorithm>
#include <cmath>

namespace mrac::ik {

namespace {
inline double clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
}  // namespace

SegmentClosest closestPointsSegments(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  // Lengths below 1e-12 m² (1 µm) are points.
  constexpr double kPoint = 1e-12;
  double s = 0, t = 0;
  if (a <= kPoint && e <= kPoint) {
    s = t = 0;
  } else if (a <= kPoint) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= kPoint) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // ≥ 0; 0 when parallel
      // Parallel (or nearly): any s is as good as another for the distance; take s = 0 first.
      s = denom > 1e-14 * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = clamp01(-c / a);
      } else if (t > 1) {
        t = 1;
        s = clamp01((b - c) / a);
      }
    }
  }
  SegmentClosest out;
  out.s = s;
  out.t = t;
  out.cp = p0 + s * d1;
  out.cq = q0 + t * d2;
  out.distance = (out.cp - out.cq).norm();
  return out;
}

CapsuleDistance capsuleDistance(const Vec3& p0, const Vec3& p1, double rp, const Vec3& q0, const Vec3& q1, double rq) {
  const SegmentClosest c = closestPointsSegments(p0, p1, q0, q1);
  CapsuleDistance out;
  out.cp = c.cp;
  out.cq = c.cq;
  out.clearance = c.distance - rp - rq;
  if (c.distance > 1e-12) {
    out.normal = (c.cp - c.cq) / c.distance;
  } else {
    // Axes meet: push apart along the line between the segment midpoints, else any normal to P.
    const Vec3 mid = 0.5 * (p0 + p1) - 0.5 * (q0 + q1);
    if (mid.norm() > 1e-12) {
      out.normal = mid.normalized();
    } else {
      const Vec3 d = p1 - p0;
      out.normal = d.norm() > 1e-12 ? d.unitOrthogonal() : Vec3::UnitZ();
    }
  }
  return out;
}

}  // namespace mrac::ik
