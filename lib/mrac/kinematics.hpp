// Forward kinematics: body placements, velocities and accelerations (body coordinates).
//
//   Xup_i = X_J(q_i) · X_tree_i,   oMi_i = oMi_λ(i) · (Xup_i)⁻¹ as a pose
//   v_i   = Xup_i v_λ(i) + S_i q̇_i
//   a_i   = Xup_i a_λ(i) + S_i q̈_i + v_i × S_i q̇_i          (a_base = q̈_base, no gravity here)
// Reads q (nq), v and a (nv); writes data.Xup, data.oMi, data.v, data.a.
#pragma once

#include <cmath>

#include "mrac/data.hpp"

namespace mrac {

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                       const Eigen::Ref<const VecX>& v);
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                       const Eigen::Ref<const VecX>& a);

/// data.oMf from data.oMi (after forwardKinematics).
void updateFramePlacements(const Model& model, Data& data);
/// One frame's placement X_WF from data.oMi (after forwardKinematics).
inline Pose framePlacement(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames[frame];
  return data.oMi[f.body] * f.placement;
}

/// sin and cos of one angle (glibc's sincos shares the argument reduction; GCC fuses a sin/cos pair
/// into it by itself, Clang does not).
inline void sinCos(double x, double& s, double& c) {
#if defined(__GLIBC__)
  ::sincos(x, &s, &c);
#else
  s = std::sin(x);
  c = std::cos(x);
#endif
}

/// Joint transform update: Xup_i = X_J(q_i) · X_tree_i for body i >= 1 at joint position qi.
inline void jointTransform(const Model& model, int i, double qi, Transform& X) {
  const Transform& T = model.X_tree[i];
  if (model.joint_type[i] == JointType::Prismatic) {  // X_J = (1, q e_z)
    X.E = T.E;
    X.r = T.r + qi * T.E.row(2).transpose();
    return;
  }
  // X_J = (Rz(q)ᵀ, 0): rows 0 and 1 of E_T mix, row 2 is unchanged (written per column: E is column-major).
  double sq, cq;
  sinCos(qi, sq, cq);
  for (int c = 0; c < 3; ++c) {
    const double e0 = T.E(0, c), e1 = T.E(1, c);
    X.E(0, c) = cq * e0 + sq * e1;
    X.E(1, c) = cq * e1 - sq * e0;
    X.E(2, c) = T.E(2, c);
  }
  X.r = T.r;
}

}  // namespace mrac
