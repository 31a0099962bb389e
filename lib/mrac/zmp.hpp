// Computed ZMP (paper Algorithm 1, method.md §2).
//
//   τ = ID(q, q̇, q̈, 0, 0)            free-space inverse dynamics; f_t = τ.head<6>() (base coordinates)
//   f_net = 0X_t⁻ᵀ f_t = [n; f]       the net ground wrench the motion needs, about the world origin
//   p_zmp = ((−n_y + h f_x) / f_z, (n_x + h f_y) / f_z, h)   on the ground plane z = h (the paper: h = 0);
//                                    the moment about p_zmp then has no horizontal part
// When f_z <= min_normal_force the motion needs the ground to pull (flight): status, no division.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

struct ZmpResult {
  Vec3 p = Vec3::Zero();  // ZMP on the ground plane (z = ground height); zero when !supported
  Vec6 f_net = Vec6::Zero();  // net ground wrench [n; f] about the world origin, world coordinates
  bool supported = false;  // false: f_z <= min_normal_force (flight or pulling ground)
};

/// Default threshold on the normal force below which the ZMP is not defined [N].
constexpr double kMinNormalForce = 1.0;

/// Runs rnea(q, v, a) and Algorithm 1 with the ground at z = ground_z. Writes data like rnea.
ZmpResult computedZmp(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                      const Eigen::Ref<const VecX>& a, double min_normal_force = kMinNormalForce,
                      double ground_z = 0.0);

/// The same on the joint transforms data already holds (rneaAtKinematics): several accelerations at one q.
ZmpResult computedZmpAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                                  const Eigen::Ref<const VecX>& a, double min_normal_force = kMinNormalForce,
                                  double ground_z = 0.0);

/// The ZMP of a net ground wrench about the world origin on the ground plane z = ground_z.
ZmpResult zmpOfWrench(const Vec6& f_net, double min_normal_force = kMinNormalForce, double ground_z = 0.0);

}  // namespace mrac
