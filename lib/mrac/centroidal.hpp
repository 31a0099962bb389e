// Centroidal momentum h_G = [k_G; l]: angular momentum about the CoM and linear momentum of the
// whole robot, world-aligned (Orin, Goswami, Lee 2013), and the centroidal momentum matrix A_G
// with h_G = A_G q̇.
//
//   h_G = GX0* Σ_i 0Xi* (I_i v_i);   A_G column of joint i = GX0* 0Xi* (Ic_i S_i)
#pragma once

#include "mrac/data.hpp"

namespace mrac {

/// Runs forwardKinematics(q, v) and centerOfMass; writes data.hg, returned.
const Vec6& centroidalMomentum(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                               const Eigen::Ref<const VecX>& v);

/// Runs crba's composite-inertia pass and centerOfMass; writes data.Ag (6 x nv), returned.
const Mat6X& centroidalMomentumMatrix(const Model& model, Data& data, const Eigen::Ref<const VecX>& q);

}  // namespace mrac
