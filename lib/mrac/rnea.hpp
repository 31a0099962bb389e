// Recursive Newton-Euler inverse dynamics (Featherstone RBDA §5.3; paper eq. 8, 10, 11).
//
//   τ = ID(q, q̇, q̈, f_ext) = H(q) q̈ + C(q, q̇) q̇ + τ_g(q) − Σ J_iᵀ f_ext,i
//
//   forward:  Xup_i = X_J(q_i) X_tree_i,
//             v_i = Xup_i v_λ + S_i q̇_i,  a_i = Xup_i a_λ + S_i q̈_i + v_i × S_i q̇_i,  a_base includes −g
//             f_i = I_i a_i + v_i ×* I_i v_i − iX0* f_ext,i
//   backward: τ_i = S_iᵀ f_i,  f_λ += Xup_iᵀ f_i
// The six base entries τ.head<6>() are f_t, the spatial force the fictitious base joint must supply
// (base coordinates, moment about the base origin); f_t = 0 when f_ext is consistent with the motion.
//
// Inputs q (nq), v, a (nv); fext: nb spatial forces [n; f] in world coordinates, moment about the
// world origin (empty = none). Writes data.Xup, v, a, f and data.tau, returned; data.oMi only with
// fext (the world placements are not needed otherwise: call forwardKinematics for them).
#pragma once

#include "mrac/data.hpp"

namespace mrac {

const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a);
const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a, const std::vector<Vec6>& fext_world);

/// rnea on the joint transforms data.Xup already holds, for the q of the last forwardKinematics (or rnea)
/// on this data: the same numbers bit for bit, without recomputing the transforms (the filter evaluates
/// several accelerations at one state; MuJoCo's mj_rne reads mj_kinematics' results the same way). With
/// fext, data.oMi must be at that q too: forwardKinematics writes it, rnea without fext does not.
const VecX& rneaAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                             const Eigen::Ref<const VecX>& a);
const VecX& rneaAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                             const Eigen::Ref<const VecX>& a, const std::vector<Vec6>& fext_world);

/// Adds the generalised forces of external wrenches to data.tau: τ −= Σ_i J_iᵀ f_ext,i, each loaded
/// body's wrench carried up its path to the base (a backward pass over those bodies only). After rnea
/// (or rneaAtKinematics) without fext at the same q, with data.oMi at q: then
/// data.tau = rnea(q, v, a, fext) to rounding (the sums are taken in another order).
void addExternalForces(const Model& model, Data& data, const std::vector<Vec6>& fext_world);

/// Generalised gravity-plus-velocity forces C(q, q̇) q̇ + τ_g(q) (rnea with q̈ = 0).
const VecX& nonLinearEffects(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                             const Eigen::Ref<const VecX>& v);

/// A wrench given at a world point p (force f and moment n about p, world coordinates) as the
/// spatial force about the world origin used by rnea's fext.
inline Vec6 wrenchAtWorldOrigin(const Vec3& p, const Vec3& f, const Vec3& n) {
  Vec6 w;
  w.head<3>() = n + p.cross(f);
  w.tail<3>() = f;
  return w;
}

}  // namespace mrac
