// Closest points of two segments, and the signed clearance of two capsules.
//
//   Segments P(s) = p0 + s (p1 − p0), Q(t) = q0 + t (q1 − q0), s, t ∈ [0, 1].
//   (s*, t*) = argmin ‖P(s) − Q(t)‖² (a convex quadratic on the unit square; Ericson, Real-Time
//   Collision Detection §5.1.9: unconstrained stationary point, then clamped edge minima).
//   Capsules (segment + radius r): clearance d = ‖P(s*) − Q(t*)‖ − r_P − r_Q (negative = overlap).
//   normal n = (P(s*) − Q(t*)) / ‖·‖ points from Q to P; the clearance rate of two moving capsules
//   is ḋ = nᵀ (ṗ_P − ṗ_Q) with ṗ the velocities of the two closest points as points of their bodies
//   (the distance is differentiable wherever the closest points are unique and apart).
// All vectors in one frame; 3-vectors only, no allocation.
#pragma once

#include "mrac/spatial.hpp"

namespace mrac::ik {

struct SegmentClosest {
  double s = 0, t = 0;  // parameters of the closest points on P and Q
  Vec3 cp = Vec3::Zero();  // closest point on P
  Vec3 cq = Vec3::Zero();  // closest point on Q
  double distance = 0;  // ‖cp − cq‖
};

/// Closest points of the segments [p0, p1] and [q0, q1] (degenerate segments are points).
SegmentClosest closestPointsSegments(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

struct CapsuleDistance {
  double clearance = 0;  // ‖cp − cq‖ − rp − rq (m)
  Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();  // closest points on the two axes
  Vec3 normal = Vec3::UnitZ();  // unit, from Q towards P (an arbitrary unit vector when the axes meet)
};

/// Clearance of capsule P (axis p0–p1, radius rp) and capsule Q (axis q0–q1, radius rq).
CapsuleDistance capsuleDistance(const Vec3& p0, const Vec3& p1, double rp, const Vec3& q0, const Vec3& q1, double rq);

}  // namespace mrac::ik
