// Forward kinematics: body placements, velocities and accelerations (body coordinates).
//
//   Xup_i = X_J(q_i) · X_tree_i,   oMi_i = oMi_λ(i) · (Xup_i)⁻¹ as a pose
//   v_i   = Xup_i v_λ(i) + S_i q̇_i
//   a_i   = Xup_i a_λ(i) + S_i q̈_i + v_i × S_i q̇_i          (a_base = q̈_base, no gravity here)
// Reads q (nq), v and a (nv); writes data.Xup, data.oMi, data.v, data.a.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                       const Eigen::Ref<const VecX>& v);
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                       const Eigen::Ref<const VecX>& v, const Eigen::Ref<const VecX>& a);

/// data.oMf from data.oMi (after forwardKinematics).
void updateFramePlacements(const Model& model, Data& data);
/// One frame's placement X_WF from data.oMi (after forwardKinematics).
inline Pose framePlacement(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames[frame];
  return data.oMi[f.body] * f.placement;
}

/// Joint transform update: Xup_i for body i >= 1 at joint position qi.
void jointTransform(const Model& model, int i, double qi, Transform& Xup);

}  // namespace mrac
