// Force distribution between the feet (paper §VI, method.md §5).
//
//   f_k = η_k f_net,  n_z,k = η_k n_z  (31, 32),  η_R = d_L / (d_R + d_L), η_L = 1 − η_R (33, 34),
//   d_k = ‖p_zmp,k − p_zmp‖ (35); n_z is the vertical moment of the net wrench about the ZMP.
//   Ankle moment, ankle frame:  n_A,k = A_R0 ((p_zmp,k − p_A,k) × f_k + n_z,k e_z)   (37, 38)
//   Geometric solution, side-by-side feet (40, 41), in the frame of the feet's mean heading:
//     x_zmp,k = x_zmp,   y_zmp,k = −z_A,k f_y / f_z + y_A,k      (removes the ankle roll torque)
// Foot ZMPs lie on the ground plane of the net ZMP (z = p_zmp.z, the soles' height). The three ZMPs are collinear with
// the net ZMP between the foot ZMPs, so the foot wrenches sum exactly to the net wrench.
#pragma once

#include "mrac/filter/support_region.hpp"

namespace mrac {

struct FootContact {
  bool in_contact = true;
  Pose ankle;  // X_WA: ankle frame in the world
  Pose sole;  // X_WS: sole frame in the world (z up, the sole on its x-y plane)
  ConvexPolygon sole_polygon;  // the sole in world x-y (ground)
};

struct FootWrench {
  Vec3 zmp = Vec3::Zero();  // foot ZMP, world (on the ground plane)
  Vec3 force = Vec3::Zero();  // f_k, world
  double moment_z = 0.0;  // n_z,k about the foot ZMP
  Vec3 ankle_moment = Vec3::Zero();  // n_A,k in the ankle frame (x roll, y pitch)
  double eta = 0.0;
  Vec6 wrench_world() const;  // [n; f] about the world origin (rnea's fext convention)
  double friction_ratio() const;  // ‖f_xy‖ / f_z (0 when f_z <= 0)
};

enum class DistributionStatus {
  Geometric = 0,  // eq. 40-41, the foot ZMPs inside their soles
  Optimised,  // general solution (Ipopt), converged
  SingleFoot,  // one foot carries everything at the net ZMP (single support, or the ZMP beyond one foot's)
  GeometricClamped,  // a foot ZMP (eq. 40-41, or the net ZMP for a single foot) left its sole and was clamped
                     // onto it: wrench sum exact only if the clamped ZMPs stay collinear around the net ZMP
  OptimiserFailed,  // Ipopt did not converge: geometric fallback used
  NoContact,
};
const char* distributionStatusName(DistributionStatus s);

struct Distribution {
  FootWrench foot[2];
  DistributionStatus status = DistributionStatus::NoContact;
  // The vertical moment shared between the feet within their friction (yaw_friction.hpp
  // assignYawMoment), the tangential forces no longer η f_net.
  bool yaw_assigned = false;
  // Both feet standing, one below the least share and raised to it (keepMinimumShare; stepping).
  bool share_raised = false;
};

/// The vertical moment of a net wrench (about the world origin) about the point p on the ground.
double verticalMomentAbout(const Vec6& f_net, const Vec3& p);

/// Foot wrenches from given foot ZMPs via η (31-38). p_zmp must lie between the foot ZMPs.
void splitByDistance(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], const Vec3 foot_zmp[2],
                     Distribution& out);

/// True when the feet are side by side: ankles level in the feet's heading frame within `tol` metres
/// along the heading and the soles' headings within `yaw_tol` radians.
bool feetSideBySide(const FootContact feet[2], double tol = 0.01, double yaw_tol = 0.05);

/// The geometric solution (40, 41), with single-foot and clamping fallbacks: every foot ZMP is on its
/// sole (projected onto it when the equations or the net ZMP put it outside).
void distributeGeometric(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], Distribution& out);

/// Both feet standing and one carrying less than `share` of the load (η < share, beyond the paper: a foot
/// that stands unloaded hovers, its corners off the floor; stepping after a landing): the split made
/// again so that it carries `share`, or as much of it as the other sole allows, the net wrench exact.
/// The light foot B's ZMP is the point of its sole nearest the net ZMP p, the other's on the line from it
/// through p, p_A = p + λ (p − p_B), λ = η_B / (1 − η_B) (η by distance, eq. 33–35), with λ reduced by
/// bisection until p_A is on sole A. Nothing when share ≤ 0, a foot is off the ground, the light foot
/// already carries `share`, p is on sole B or off sole A. Sets out.share_raised when it acts.
void keepMinimumShare(const Vec6& f_net, const Vec3& p_zmp, const FootContact feet[2], double share, Distribution& out);

}  // namespace mrac
