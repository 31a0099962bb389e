// Composite rigid-body algorithm: the joint-space inertia (mass matrix) H(q) (RBDA §6.2).
//
//   Ic_i = I_i + Σ_children Xup_cᵀ Ic_c Xup_c      (backward)
//   H_ii = S_iᵀ Ic_i S_i,  F = Ic_i S_i,  H_ij = S_jᵀ (Xᵀ…F) along the path to the base
// The base block H[0:6, 0:6] = Ic_base (base coordinates, matching v = [ω_B; v_B]).
// Reads q; writes data.Xup, data.oMi, data.Ic and data.M (full, symmetric), returned.
#pragma once

#include "mrac/data.hpp"

namespace mrac {

const MatX& crba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);

/// Xᵀ I X for a spatial inertia I in body coordinates and X = body X parent: the inertia in the parent.
Mat6 inertiaToParent(const Transform& X, const Mat6& I);

}  // namespace mrac
