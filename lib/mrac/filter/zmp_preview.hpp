// Torso preview (beyond the paper; docs/filter.md "The torso preview"): a horizontal torso offset,
// planned over the whole clip before the filter runs, that moves the ZMP of the reference inside the
// support ahead of its excursions. The time-local filter (§V) reacts only once the commanded ZMP is
// outside: an excursion of e beyond the support for a time t then needs a CoM offset that grows as
// e (cosh(t/T) − 1), T = √(h/g), which a long excursion carries past the torso's offset limit. Started
// ahead of it, the same ZMP correction needs an offset of at most e.
//
// The model is the linear inverted pendulum of the CoM at its standing height h above the ground:
// a horizontal CoM offset c moves the ZMP by c − T² c̈. Per horizontal axis, with d_k the ZMP
// correction the reference needs at step k (its ZMP projected onto the support shrunk by the filter's
// margin and the preview's own, minus the ZMP; 0 inside and in flight), the offset solves
//
//   c_k − (T²/Δt²) (c_{k+1} − 2 c_k + c_{k−1}) = d_k,   c_{−1} = c_N = 0,
//
// the discrete form of c − T² c̈ = d: a tridiagonal system (diagonally dominant, solved in O(N) by the
// Thomas algorithm). Its solution is the bounded one, c(t) = (1/2T) ∫ e^{−|t−s|/T} d(s) ds in the
// continuous limit: it starts moving about T before an excursion, peaks at no more than max |d|, and
// decays to 0 about T after it; 0 where the reference never leaves the support. The torso offset is
// c / ρ, ρ the CoM's displacement per unit of torso (base) displacement with both soles fixed (the
// legs take part of the motion: ρ < 1), measured on the standing posture by DoubleSupport.
//
// The filter then tracks the reference torso plus this offset (MracFilter::setTorsoPreview) and keeps
// its own modification and synchronisation (§V-B, V-C) for what the pendulum model leaves.
#pragma once

#include <vector>

#include "mrac/filter/support_region.hpp"
#include "mrac/robot.hpp"

namespace mrac {

struct ZmpPreviewOptions {
  double margin = 0.01;  // [m] inside the filter's shrunk support: where the preview puts the ZMP
  double gravity = 9.81;  // [m/s²]
};

/// The preview offset of the torso per step (world, horizontal; z = 0), with its velocity and
/// acceleration (central differences of the same discrete solution).
struct TorsoPreview {
  std::vector<Vec3> p, v, a;
  double com_height = 0;  // h [m] above the ground
  double rho = 1;  // CoM displacement per torso displacement, feet fixed
  double max_offset = 0;  // max_k |p_k| [m]
  double max_correction = 0;  // max_k |d_k| [m]
  int steps_corrected = 0;  // steps with d_k ≠ 0
  bool empty() const { return p.empty(); }
};

/// ρ: the horizontal CoM displacement per unit of base displacement (mean of x and y) with both soles
/// fixed where robot.standing_q places them, by central differences of 1 cm on the standing posture.
double comPerTorsoDisplacement(const Robot& robot);

/// The preview of a reference whose ZMP at step k is zmp[k] (world; supported[k] false in flight) at
/// time step dt, against the support `support_shrunk` (the filter's, shrunk by its margin), the ground
/// at ground_z. Throws std::invalid_argument on mismatched sizes or a non-positive dt.
TorsoPreview planTorsoPreview(const Robot& robot, const std::vector<Vec2>& zmp, const std::vector<char>& supported,
                              const ConvexPolygon& support_shrunk, double ground_z, double dt,
                              const ZmpPreviewOptions& options = {});

/// d_k for one step: the ZMP `zmp` projected onto `target` (the step's support shrunk by the filter's
/// margin and then the preview's), minus the ZMP; 0 inside, in flight or for a non-finite ZMP.
Vec2 zmpCorrection(const ConvexPolygon& target, const Vec2& zmp, bool supported);

/// The preview for the ZMP corrections d (one per step, zmpCorrection's; each step may have its own
/// support, as a stepping clip's): the same plan as planTorsoPreview from there on.
TorsoPreview planTorsoPreview(const Robot& robot, const std::vector<Vec2>& correction, double ground_z, double dt,
                              const ZmpPreviewOptions& options = {});

}  // namespace mrac
