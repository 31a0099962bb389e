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
//   With Ends (what solveIk uses), the output also starts and ends at rest in the standing posture:
//   - ramp-in (the last T_r of the lead-in, τ = t − T_lead ∈ [−T_r, 0), u = −τ/T_r): the mirror of the
//     lead-out, p = P₀ − v₀ T_r φ(u), R = exp₃(−ω₀ T_r φ(u)) R₀ with the first segment's rates v₀, ω₀,
//     so the clip is entered at its own velocity (the lead-in blend, over the T_lead − T_r before it,
//     ends at rest where the ramp starts: no velocity step where the clip begins);
//   - return (after the lead-out, T_ret): minimum jerk from the lead-out's end frame E back to the
//     start frame, T_ret = clamp(1.875 max(|Δp| / v_ret, |Δθ| / ω_ret), T_ret,min, T_ret,max) (1.875 d/T
//     is the minimum-jerk peak speed), then held for T_hold.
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

/// How the resampled motion begins and ends (the defaults: no ramp, no return).
struct Ends {
  double lead_in = 0;  // T_lead (s): from the start frame to the clip's frame 0 (ramp included)
  double ramp = 0;  // T_r (s, ≤ T_lead): the last part of the lead-in, entering the clip at its velocity
  double lead_out = 0;  // T_out (s): after the last frame the motion decays to rest
  bool return_to_start = false;  // then back to the start frame, and held
  double return_speed = 0.4;  // v_ret (m/s): the landmarks' peak speed on the way back
  double return_angular_speed = 0.8;  // ω_ret (rad/s)
  double return_min = 1.0, return_max = 4.0;  // T_ret bounds (s)
  double hold = 0.5;  // T_hold (s): at the start frame, at rest, at the very end
};

class LandmarkInterpolator {
 public:
  /// `start`: the lead-in's first frame (used only when lead_in > 0). Throws std::invalid_argument
  /// for an empty motion or a non-positive rate.
  LandmarkInterpolator(const LandmarkMotion& motion, const LandmarkFrame& start, double lead_in, double lead_out = 0.0);
  LandmarkInterpolator(const LandmarkMotion& motion, const LandmarkFrame& start, const Ends& ends);

  double leadIn() const { return lead_in_; }
  /// Lead-in, the clip, the lead-out, the return and the hold: T_lead + (frames − 1) / rate + T_out + T_ret + T_hold.
  double duration() const { return duration_; }
  /// When the clip's motion ends and the return to the start frame begins (s): T_lead + clip + T_out.
  double returnStart() const { return lead_in_ + clip_ + lead_out_; }
  /// When the start frame is reached and held (s): duration() − T_hold (= duration() without a return).
  double holdStart() const { return returnStart() + return_; }
  /// The landmarks at time t (s, 0 = start of the lead-in). No allocation.
  void at(double t, LandmarkFrame& out) const;

 private:
  void clipAt(double tau, LandmarkFrame& out) const;
  void leadOutAt(double tau, LandmarkFrame& out) const;
  void rampAt(double tau, LandmarkFrame& out) const;
  const LandmarkMotion& motion_;
  LandmarkFrame start_, end_;  // end_: where the lead-out comes to rest
  double lead_in_, ramp_ = 0, lead_out_, clip_, return_ = 0, hold_ = 0, duration_;
};

/// The landmark motion low-passed by a Gaussian of `sigma` seconds (above). sigma ≤ 0 copies.
LandmarkMotion smoothLandmarks(const LandmarkMotion& motion, double sigma);
/// The same low-pass, on motion's own frames (the same numbers, bit for bit): no copy of the clip,
/// only a ring of the ⌈3σ·rate⌉ + 1 input frames the Gaussian still reaches back to (issue 18). Frames
/// made on demand (motion.frame_source) are low-passed as they are made (lowPassFrame, the same numbers).
void smoothLandmarksInPlace(LandmarkMotion& motion, double sigma);

/// The landmarks the robot's task frames show at configuration q (positions and orientations of
/// each landmark that has a task frame; the others invalid).
LandmarkFrame robotLandmarks(const Robot& robot, const Eigen::Ref<const VecX>& q);

}  // namespace mrac::ik
