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

#include <cmath>

#include "mrac/filter/force_distribution.hpp"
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

/// The friction pyramid's coefficient inscribed in Coulomb's cone of coefficient mu (|f_x|, |f_y| ≤ μ/√2 f_z
/// keeps |f_t| ≤ μ f_z, what the report checks per foot): the filter's yaw bound and moment sharing use it.
inline double pyramidFriction(double mu) { return mu / std::sqrt(2.0); }

/// Two feet, each its own friction rectangle (its sole's inscribed rectangle in the sole's frame), with
/// the normal forces fz_k and foot ZMPs p_k a force distribution gave them: the interval of vertical
/// moments about p (the net ZMP) that the two contacts carry together, the net tangential force f_xy
/// split freely between them (the contact wrench cone of both feet at those loads: opposed tangential
/// forces at the feet make a couple). n_z(f_R) = Σ_k [τ_k(f_k) + ((p_k − p) × f_k)_z], f_L = f_xy − f_R,
/// τ_k Caron's bound of foot k: concave (upper) and convex (lower) piecewise linear in f_R, so the
/// extremes lie where two of the lines bounding the feet's friction or kinking the bounds cross; all
/// (16 lines, 120 crossings) are tried. A foot with fz_k ≤ 0 carries nothing (f_k = 0). `f_lo`, `f_hi`:
/// the right foot's tangential force at each extreme. `carried` false when no split is feasible (a foot
/// ZMP beyond its rectangle, or the tangential force beyond both feet's friction).
struct TwoFootYaw {
  double lo = 0.0, hi = 0.0;
  bool carried = false;
  Vec2 f_lo = Vec2::Zero(), f_hi = Vec2::Zero();
};
TwoFootYaw twoFootYawInterval(const SupportRectangle rect[2], const double fz[2], const Vec3 zmp[2], const Vec2& f_xy,
                              const Vec3& p, double mu);

/// Shares the vertical moment between the feet within their friction: when a two-foot distribution's
/// foot wrenches (the paper's η split gives each foot the same moment per newton, eq. 31-32) ask a foot
/// for more vertical moment than its rectangle carries, and the net moment is within twoFootYawInterval,
/// the tangential forces are moved from the η split along the straight line towards the extreme's split,
/// as little as needed (bisection), and each foot's moment set at the same fraction of its own interval.
/// Normal forces and foot ZMPs are kept, so the foot wrenches still sum exactly to the net wrench; the
/// ankle moments are recomputed (eq. 37-38). Returns true when it changed the distribution.
bool assignYawMoment(const Vec6& f_net, const Vec3& p, const SupportRectangle rect[2], double mu,
                     const FootContact feet[2], Distribution& d);

}  // namespace mrac
