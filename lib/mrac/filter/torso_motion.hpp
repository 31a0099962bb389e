// The torso (floating base) motion as the filter's task descriptor x_t (paper eq. 12):
// pose (R_WT, p_WT), velocity [ω_W; ṗ_WT] and acceleration [ω̇_W; p̈_WT], all in world coordinates.
// With this choice E(x) of eq. 12 is block-diag(R_WT, R_WT) applied to the body twist, and eq. 29
// becomes Δẍ_t = block-diag(R_WT, R_WT) Δa_t (the velocity-product terms cancel in the difference).
#pragma once

#include "mrac/spatial.hpp"

namespace mrac {

struct TorsoMotion {
  Pose X;  // X_WT
  Vec6 xd = Vec6::Zero();  // [ω_W; ṗ_WT]
  Vec6 xdd = Vec6::Zero();  // [ω̇_W; p̈_WT]
};

/// From the base entries of (q, v, a): body twist v_B = [ω_B; v_B] and body spatial acceleration.
TorsoMotion torsoFromBase(const Pose& X_WB, const Vec6& v_B, const Vec6& a_B);
/// The body spatial acceleration that realises the world classical acceleration xdd at velocity v_B.
Vec6 baseAccelerationFromWorld(const Pose& X_WB, const Vec6& v_B, const Vec6& xdd);
/// Semi-implicit Euler step of a torso motion with its acceleration xdd.
void integrateTorso(TorsoMotion& m, double dt);
/// Eq. 16: [½ Σ c_j × c_j,m ; p_m − p] (columns of R_WT and of the target R_m).
Vec6 torsoError(const Pose& current, const Pose& target);

}  // namespace mrac
