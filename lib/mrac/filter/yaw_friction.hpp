// The vertical (yaw) moment that friction lets the support carry (beyond the paper; docs/filter.md
// "The yaw moment"). The paper keeps the ZMP inside the support but never asks whether the feet can
// carry the ground wrench's vertical moment: a torso that turns fast (a dance spin, a punch) needs more
// than friction gives, and the replayed robot's soles turn on the floor (CMU 131_04 on ASIMO: 154 % of
// the support's capacity at 7.41 s, the feet slide and tip).
//
// The support is taken as a rectangle of the stance frame inscribed in the support polygon, in contact
// at its four corners with a friction pyramid μ (MuJoCo's default cone). For a ground wrench with force
// f and moments τ about the rectangle's centre (stance frame), the contact forces exist if and only if
// (Caron, Pham, Nakamura, "Stability of surface contacts for humanoid robots: closed-form formulae of the
// contact wrench cone for rectangular support areas", ICRA 2015)
//   |f_x|, |f_y| ≤ μ f_z,  |τ_x| ≤ Y f_z,  |τ_y| ≤ X f_z,  τ_min ≤ τ_z ≤ τ_max,
//   τ_min = −μ (X + Y) f_z + |Y f_x − μ τ_x| + |X f_y − μ τ_y|,
//   τ_max = +μ (X + Y) f_z − |Y f_x + μ τ_x| − |X f_y + μ τ_y|,
// X, Y the half-lengths. The inscribed rectangle holds less than the whole support (conservative).
#pragma once

#include "mrac/filter/support_region.hpp"

namespace mrac {

/// A rectangle of the ground: centre (world x-y), the stance frame's yaw rotation R_W,stance (2 x 2) and
/// the half-lengths along its x and y axes.
struct SupportRectangle {
  Vec2 centre = Vec2::Zero();
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  double half_x = 0.0, half_y = 0.0;
};

/// The largest rectangle of the stance frame (yaw R_W,stance) inside the polygon that is its bounding
/// box in that frame scaled about the box's centre (bisection on the scale: all four corners inside).
/// Half-lengths 0 for a polygon below 3 vertices.
SupportRectangle inscribedRectangle(const ConvexPolygon& polygon, const Mat3& stance_R);

/// The interval of vertical moments n_z about the ZMP p (world, on the ground) that the rectangle's
/// corners can carry together with the net force f (world): Caron et al.'s τ_min ≤ τ_z ≤ τ_max moved
/// from the rectangle's centre to p. `carried` false (and the interval meaningless) when no vertical
/// moment can be: the ZMP outside the rectangle, or a tangential component beyond μ f_z. Otherwise
/// lo ≤ hi always (the formula's two absolute values are each at most μ times the part they bound).
struct YawInterval {
  double lo = 0.0, hi = 0.0;
  bool carried = false;
};
YawInterval yawMomentInterval(const SupportRectangle& rect, const Vec3& f, const Vec3& p, double mu);

}  // namespace mrac
