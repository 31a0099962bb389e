// Frame Jacobians and J̇q̇.
//
//   J_F (6 x nv), rows [ω_W; v_F,W]: angular velocity and velocity of the frame origin, both in
//   world coordinates ("world-aligned at the frame origin"):  [ω; ṗ_WF] = J_F q̇.
//   Column of a revolute joint on the frame's path: [a; a × (p_WF − p_WJ)], a = the joint axis in W;
//   prismatic: [0; a]; base: ω_B → [R_WB; −S(p_WF − p_WB) R_WB], v_B → [0; R_WB].
//   J̇_F q̇ = [ω̇; p̈_WF] at q̈ = 0, the classical acceleration bias.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

/// data.J = J_F at the configuration of the last forwardKinematics; returns data.J.
const Mat6X& frameJacobian(const Model& model, Data& data, int frame);
/// Writes J_F into J (6 x nv, caller-sized).
void frameJacobian(const Model& model, const Data& data, int frame, Eigen::Ref<Mat6X> J);

/// The frame's classical acceleration [ω̇_W; p̈_WF] from data.v and data.a of the last
/// forwardKinematics(q, v, a): equals J_F a + J̇_F v.
Vec6 frameClassicalAcceleration(const Model& model, const Data& data, int frame);

/// J̇_F q̇: runs forwardKinematics(q, v, 0) and returns the classical acceleration bias.
Vec6 frameJdotQdot(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                   int frame);

/// The frame's spatial velocity as [ω_W; ṗ_WF] from data.v of the last forwardKinematics(q, v).
Vec6 frameVelocity(const Model& model, const Data& data, int frame);

}  // namespace mrac
