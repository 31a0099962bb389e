// Generalised coordinates: q = [p_WB, quat_WB (w, x, y, z), joints] (nq), v = [ω_B, v_B, joints] (nv).
#pragma once

#include <random>

#include "mrac/model.hpp"

namespace mrac {

/// Base at the origin with identity orientation; joints at 0 clamped into their limits.
VecX neutralConfiguration(const Model& model);

/// q_out = q ⊕ v·dt: the base moves along the screw of its body twist v_B·dt, joints add.
void integrate(const Model& model, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, double dt,
               Eigen::Ref<VecX> q_out);

/// A configuration with joints uniform within their limits (continuous joints in [-π, π]) and a
/// random base pose (position within `base_radius` of the origin, uniform orientation).
VecX randomConfiguration(const Model& model, std::mt19937& rng, double base_radius = 1.0);

/// The base placement X_WB encoded in q.
Pose basePose(const Eigen::Ref<const VecX>& q);
/// Writes X_WB into q (quaternion w first, w >= 0).
void setBasePose(const Pose& X_WB, Eigen::Ref<VecX> q);

}  // namespace mrac
