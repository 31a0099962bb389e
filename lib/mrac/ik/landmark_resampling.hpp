// Landmark motion at any time: the mocap-rate LandmarkMotion resampled for the control rate.
//
//   Clip time τ = t − T_lead; frame coordinate u = τ · rate, segment i = ⌊u⌋, s = u − i.
//   Positions: uniform Catmull–Rom through the frames (C¹; ends extended linearly, P₋₁ = 2P₀ − P₁):
//     p(s) = ½ [2P_i + (P_{i+1} − P_{i−1}) s + (2P_{i−1} − 5P_i + 4P_{i+1} − P_{i+2}) s²
//               + (3P_i − P_{i−1} − 3P_{i+1} + P_{i+2}) s³]
//   Rotations: slerp between R_i and R_{i+1} (shortest arc).
//   Validity: valid at t when valid at frames i and i+1 (an invalid neighbour is replaced by the
//   segment end, so Catmull–Rom degrades to a one-sided tangent).
//   Lead-in (t < T_lead): from a start frame (the robot's standing landmarks) to frame 0 along the
//   minimum-jerk profile σ(t/T_lead), σ(x) = 10x³ − 15x⁴ + 6x⁵: p = (1−σ) p_start + σ p₀,
//   R = slerp(R_start, R₀, σ).
//   Lead-out (τ beyond the last frame N, u = (τ − τ_N)/T_out ∈ [0, 1]): the last segment's rates
//   v_N = (P_N − P_{N−1})·rate, ω_N = log₃(R_N R_{N−1}ᵀ)·rate decay to rest,
//   p = P_N + v_N T_out φ(u), R = exp₃(ω_N T_out φ(u)) R_N, φ(u) = u − u³ + u⁴/2
//   (φ'(0) = 1, φ''(0) = 0, φ'(1) = φ''(1) = 0): the motion stops smoothly instead of abruptly.
//
//   Pre-filter (smoothLandmarks, batch): mocap noise differentiated twice at 120 Hz gives landmark
//   accelerations of tens of m/s² and rad/s² (0.2° of jitter per frame is 50 rad/s²), which the IK
//   would follow up to its acceleration bounds, and which put the reference ZMP metres out. Each
//   landmark is smoothed by a zero-phase Gaussian of σ seconds (truncated at ±3σ, weights renormalised
//   over the valid frames present: a convex combination, so the ends are not pulled):
//     p'_i = Σ_j w_ij p_j,   R'_i = R_i exp₃(Σ_j w_ij log₃(R_iᵀ R_j))   (one step of the Karcher mean)
//   (−3 dB at 0.13/σ: 4.4 Hz for σ = 0.03 s; standing human motion lies below ~3 Hz).
#pragma once

#include "mrac/mocap/landmarks.hpp"
#include "mrac/robot.hpp"

namespace mrac::ik {

class LandmarkInterpolator {
 public:
  /// `start`: the lead-in's first frame (used only when lead_in > 0). Throws std::invalid_argument
  /// for an empty motion or a non-positive rate.
  LandmarkInterpolator(const LandmarkMotion& motion, const LandmarkFrame& start, double lead_in, double lead_out = 0.0);

  double leadIn() const { return lead_in_; }
  /// Lead-in, the clip and the lead-out: T_lead + (frames − 1) / rate + T_out.
  double duration() const { return duration_; }
  /// The landmarks at time t (s, 0 = start of the lead-in). No allocation.
  void at(double t, LandmarkFrame& out) const;

 private:
  void clipAt(double tau, LandmarkFrame& out) const;
  const LandmarkMotion& motion_;
  LandmarkFrame start_;
  double lead_in_, lead_out_, clip_, duration_;
};

/// The landmark motion low-passed by a Gaussian of `sigma` seconds (above). sigma ≤ 0 copies.
LandmarkMotion smoothLandmarks(const LandmarkMotion& motion, double sigma);

/// The landmarks the robot's task frames show at configuration q (positions and orientations of
/// each landmark that has a task frame; the others invalid).
LandmarkFrame robotLandmarks(const Robot& robot, const Eigen::Ref<const VecX>& q);

}  // namespace mrac::ik
