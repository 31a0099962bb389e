// Centre of mass and its Jacobian.
//
//   p_WCoM = Σ m_i p_WCi / M
//   J_CoM (3 x nv): column of joint j = a_j × (Σ_{subtree j} m c − m_sub,j p_WJ) / M (revolute),
//   m_sub,j a_j / M (prismatic); base ω_B → −S(p_WCoM − p_WB) R_WB, v_B → R_WB.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

/// Runs forwardKinematics(q); writes data.com, data.subtree_mass and data.subtree_mc; returns data.com.
const Vec3& centerOfMass(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);

/// Runs centerOfMass(q); writes data.Jcom, returned.
const Mat3X& comJacobian(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);

}  // namespace mrac
