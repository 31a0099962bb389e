// Self-collision constraint of one capsule pair: clearance and its gradient in the joint rates.
//
//   d(q) = ‖c_a − c_b‖ − r_a − r_b               (capsule_distance, at the placements of data.oMi)
//   ḋ = nᵀ (J_a(c_a) − J_b(c_b)) q̇ = G q̇         n = (c_a − c_b)/‖c_a − c_b‖
//   J_x(c) (3 x n): the point Jacobian of c as a point of body x; the column of the joint of body i
//   on the path from x to the base is z_i × (c − o_i) (revolute) or z_i (prismatic), with z_i, o_i
//   the joint axis and origin in the frame of data.oMi. Joints on both paths cancel
//   (nᵀ (z × (c_a − c_b)) = 0). Base motion moves both capsules alike and does not enter.
//   G(column_of_body[i]) collects the joint of body i; bodies with −1 (not variables) are skipped.
//   Velocity damper (cclik): G δq ≥ −ξ Δt (d − d_s)/(d_i − d_s) when d < d_i.
// Reads data.oMi (after forwardKinematics); no allocation.
#pragma once

#include <vector>

#include "mrac/data.hpp"
#include "mrac/ik/capsule_distance.hpp"
#include "mrac/robot.hpp"

namespace mrac::ik {

/// Clearance of robot.capsule_pairs[pair] at data.oMi.
CapsuleDistance capsulePairClearance(const Robot& robot, const Data& data, int pair);

/// The same, and the gradient row G (G.size() = number of variables).
CapsuleDistance capsulePairGradient(const Robot& robot, const Data& data, int pair,
                                    const std::vector<int>& column_of_body,
                                    Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> G);

}  // namespace mrac::ik
