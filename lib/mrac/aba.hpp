// Articulated-body algorithm: forward dynamics q̈ = FD(q, q̇, τ, f_ext) (RBDA §7.3), floating base.
//
//   pass 1: v_i, c_i = v_i × S_i q̇_i, IA_i = I_i, pA_i = v_i ×* I_i v_i − iX0* f_ext,i
//   pass 2: U_i = IA_i S_i, D_i = S_iᵀ U_i, u_i = τ_i − S_iᵀ pA_i,
//           IA_λ += Xᵀ (IA_i − U_i U_iᵀ / D_i) X,  pA_λ += Xᵀ (pA_i + Ia c_i + U_i u_i / D_i)
//   base:   a_0 = IA_0⁻¹ (τ_base − pA_0) (gravity offset included), q̈_base = a_0 − 0X_W (−g)
//   pass 3: a_i = Xup_i a_λ + c_i, q̈_i = (u_i − U_iᵀ a_i) / D_i, a_i += S_i q̈_i
// τ has nv entries (τ.head<6>() is a force applied to the base, usually 0); fext as in rnea.
// Writes data.IA, pA, c, U, D, u, a and data.qdd, returned.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

const VecX& aba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                const Eigen::Ref<const VecX>& tau);
const VecX& aba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                const Eigen::Ref<const VecX>& tau, const std::vector<Vec6>& fext_world);

/// The articulated-body inertia of the whole tree seen at the floating base (passes 1-2 of ABA on
/// inertias only), base coordinates: f_base = I^A a_base + bias when the joints are free
/// (the paper's I(q) of eq. 27). Reads q; writes data.IA; returns data.IA[0].
const Mat6& baseArticulatedInertia(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);

}  // namespace mrac
