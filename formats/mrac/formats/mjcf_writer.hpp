// ModelDescription → MuJoCo 2.2.2 MJCF text: the same robot for MuJoCo, written from the URDF-level
// description (not from the compiled Model), so MuJoCo checks our compile step independently.
//
//   one <body> per link of the base's subtree, in tree order, named after the link, placed at its
//   joint origin (pos, quat w x y z); the base body carries a free joint named "root";
//   revolute → hinge, continuous → unlimited hinge, prismatic → slide (URDF axis, joint at the
//   child frame origin), fixed → no joint (MuJoCo welds the body to its parent);
//   <inertial pos mass [quat] diaginertia>: the link's inertia in the link frame, diagonalised here in
//   double precision (MuJoCo 2.2.2's own diagonalisation of fullinertia is only good to ~1e-7);
//   links without mass get no <inertial>, point masses diaginertia 0 (MuJoCo accepts both on
//   welded bodies); a fixed-joint link whose inertia MuJoCo rejects on its own (A + B < C: real
//   URDFs have them, e.g. TALOS's gripper motor links) is lumped into its parent link, which is the
//   same rigid body; each extra frame (desc.frames) becomes a <site> named after it.
// Nothing else changes the dynamics: inertia never comes from geoms, armature, damping, friction
// loss and stiffness are 0, joints are unlimited unless `joint_limits`, no actuators.
// Links above the floating base (massless "world" links, dropped by compileModel) are not written.
#pragma once

#include <string>
#include <vector>

#include "mrac/model.hpp"
#include "mrac/robot.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

/// A sole for simulation: one sphere geom per polygon vertex (named verify::soleCornerGeom(frame, k)), whose
/// lowest point is the vertex in the sole plane: the contact points of a flat foot are the polygon's
/// corners, and the support polygon MuJoCo can produce is exactly the sole polygon.
struct MjcfSole {
  std::string frame;  // a link or an extra frame of the description
  std::vector<Eigen::Vector2d> polygon;  // in the sole frame (x, y), z = 0 is the sole plane
};

struct MjcfOptions {
  std::string model_name;  // empty = desc.name
  double timestep = 0.002;  // s
  std::string integrator = "RK4";  // "Euler", "RK4" (2.2.2 has no "implicitfast")
  bool joint_limits = false;  // true: limited="true" range="lower upper" from the URDF limits
  bool floor = false;  // a ground plane at z = 0; false: contacts disabled altogether
  std::vector<MjcfSole> soles;  // sole corner geoms (the only collision geoms besides the floor)
  bool fuse_fixed_links = false;  // fusestatic="true": MuJoCo merges fixed links into their moving body
                                  // (one MuJoCo body per moving body, as our Model; link names are lost,
                                  // and MuJoCo's re-diagonalised inertias are good to ~1e-7 only)
  double sole_corner_radius = 0.005;  // m
};

/// The MJCF document. Throws ModelError (naming desc.source) when the description is not a tree,
/// the base link or a sole frame does not exist, or a moving link carries no mass.
std::string writeMjcf(const ModelDescription& desc, const MjcfOptions& opt = {});

/// The description a robot's Model is compiled from: the URDF with the config's extra frames, base
/// link and name applied (what buildRobot compiles).
ModelDescription configuredDescription(ModelDescription urdf, const RobotConfig& config);

/// The config's two soles (right, left) for MjcfOptions::soles.
std::vector<MjcfSole> mjcfSoles(const RobotConfig& config);

}  // namespace mrac::formats
