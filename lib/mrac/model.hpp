// The plain robot description (what a reader fills, SI units) and the compiled, immutable Model.
//
// Parse, then compile: formats/ fills a `ModelDescription` from a URDF (or tests build one in
// code); `compileModel` validates it and turns it into the indexed `Model` the algorithms use.
//
// Compiled layout (docs/notation.md):
//   bodies 0..nb-1 in depth-first order, body 0 = the floating base, parent[0] = -1;
//   fixed joints are merged: their links become frames on the moving body that carries them;
//   every moving joint acts about (revolute) or along (prismatic) the z axis of its body frame
//   (the compiler rotates the body frame so; URDF link frames are kept as `frames`);
//   q = [p_WB (3), quaternion of R_WB as (w, x, y, z) (4), joint positions]       (nq = 7 + nj)
//   v = [ω_B, v_B (base spatial velocity in base coordinates, 6), joint rates]     (nv = 6 + nj)
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "mrac/spatial.hpp"

namespace mrac {

/// A model that cannot be compiled: names the source, the element and what is wrong.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { Revolute, Continuous, Prismatic, Fixed, Floating };

struct LinkDescription {
  std::string name;
  bool has_inertial = false;
  double mass = 0.0;
  Pose inertial_origin;  // placement of the inertial frame in the link frame
  Mat3 inertia = Mat3::Zero();  // about the COM, in the inertial frame
};

struct JointDescription {
  std::string name;
  JointType type = JointType::Fixed;
  std::string parent, child;
  Pose origin;  // placement of the child link frame in the parent link frame at q = 0
  Vec3 axis = Vec3::UnitZ();  // in the child (joint) frame
  double lower = 0, upper = 0, velocity = 0, effort = 0;  // URDF limits (0 = not given)
  bool has_limits = false;
};

/// A frame fixed to a link (or to another frame): config extra frames, sensor frames.
struct FrameDescription {
  std::string name;
  std::string parent;  // link or frame name
  Pose placement;  // in the parent frame
};

struct ModelDescription {
  std::string name;
  std::string source;  // file the description came from (for messages)
  std::vector<LinkDescription> links;
  std::vector<JointDescription> joints;
  std::vector<FrameDescription> frames;
  std::string root;  // floating-base link; empty = the URDF root link
};

struct Frame {
  std::string name;
  int body = 0;  // moving body the frame is fixed to
  Pose placement;  // X_BF: the frame in the body frame
};

struct Model {
  std::string name;
  std::string source;

  int nb = 0;  // bodies (the base included)
  int nq = 0, nv = 0;
  int nj = 0;  // actuated joints (nv - 6)

  // Per body.
  std::vector<int> parent;
  std::vector<JointType> joint_type;  // body 0: Floating; others Revolute/Continuous/Prismatic
  std::vector<Transform> X_tree;  // λ(i) body frame → body i frame at q_i = 0
  std::vector<Inertia> inertia;  // body inertia in the body frame (merged links included)
  std::vector<Mat6> inertia_matrix;  // the same as a 6x6 matrix
  std::vector<int> idx_q, idx_v;  // first coordinate of the body's joint
  std::vector<std::string> body_name;  // the URDF link that carries the joint
  std::vector<std::string> joint_name;
  std::vector<int> subtree_end;  // bodies i..subtree_end[i]-1 are i's subtree (depth-first)

  // Per actuated joint j (0..nj-1); its entries in q and v (τ, Jacobian columns): jointQ(j), jointV(j).
  std::vector<double> lower, upper, velocity_limit, effort_limit;
  std::vector<bool> bounded;  // false for continuous joints

  std::vector<Frame> frames;  // every URDF link, plus extra frames
  std::vector<int> source_joint_order;  // actuated-joint indices in the order the description (URDF file) lists them

  double total_mass = 0.0;
  Vec3 gravity = Vec3(0, 0, -9.81);

  int frameId(const std::string& name) const;  // -1 when absent
  int jointIndex(const std::string& name) const;  // actuated-joint index j, -1 when absent
  int bodyOfJoint(int j) const { return j + 1; }  // body i carries joint j = i - 1
  int jointQ(int j) const { return idx_q[bodyOfJoint(j)]; }  // joint j's entry in q (MuJoCo's jnt_qposadr)
  int jointV(int j) const { return idx_v[bodyOfJoint(j)]; }  // in v, a, τ and the Jacobians' columns (jnt_dofadr)
};

/// Validates `desc` and compiles it. Throws ModelError naming desc.source, the element and the fault.
Model compileModel(const ModelDescription& desc);

/// Checks one link's inertial data: mass >= 0, inertia symmetric positive definite, or all zero
/// (a point mass, or with mass 0 a massless frame link). The triangle inequality is checked by
/// compileModel on each rigid body after fixed links are merged.
/// Returns an empty string when valid, else what is wrong.
std::string checkInertial(const LinkDescription& link);

}  // namespace mrac
