// Smoothing of a sampled trajectory by a cardinal B-spline kernel, with analytic derivatives.
//
//   x_s(t) = Σ_i x_i · Δt · K(t − t_i),   K(t) = (1/h) N_p(t/h + (p+1)/2)
//   N_p: the cardinal B-spline of degree p (knots 0..p+1), h = m Δt its knot spacing (m integer).
//   N_p(u) = (1/p!) Σ_{i=0}^{p+1} (−1)^i C(p+1, i) (u − i)₊^p, derivatives termwise.
//   At the samples: x_s(t_k) = Σ_{j=−L}^{L} w⁰_j x_{k−j},  ẋ_s(t_k) = Σ w¹_j x_{k−j},  ẍ_s(t_k) = Σ w²_j x_{k−j},
//   w^r_j = Δt · K^{(r)}(j Δt),  L = ⌊(p+1) m / 2⌋ (the kernel's half support in samples).
// Properties (what the IK relies on):
//   • K ≥ 0 and Σ_j Δt K(t − t_j) = 1 for every t (N_p contains a box of width h = m Δt), so x_s(t) is
//     a convex combination of samples: bounds on x hold for x_s at every t (joint position limits).
//   • ẋ_s(t) = Σ_i Δt K_{p−1}(t − t_i + h/2) (x_i − x_{i−m}) / (m Δt): a convex combination of mean
//     rates over m steps, so a bound on the step rates |x_{i+1} − x_i| / Δt holds for ẋ_s (velocity limits).
//   • x_s is C^{p−1}: p = 3 gives continuous ẍ and bounded (piecewise constant) jerk. Zero phase,
//     delay L samples when streamed. Ends: the first and last samples are held.
// No allocation after construction.
#pragma once

#include <vector>

#include "mrac/spatial.hpp"

namespace mrac::ik {

class BsplineKernel {
 public:
  /// degree p ∈ [3, 7], knot spacing m ≥ 1 samples, sample period dt (s).
  BsplineKernel(int degree, int knot_samples, double dt);
  int degree() const { return p_; }
  int knotSamples() const { return m_; }
  double dt() const { return dt_; }
  int halfWidth() const { return L_; }
  /// w^order_j for order 0 (value), 1 (rate), 2 (acceleration), j ∈ [−L, L].
  double weight(int order, int j) const { return w_[order][j + L_]; }
  /// K^{(order)}(t) for any t (order 0..2).
  double kernel(int order, double t) const;

 private:
  int p_, m_, L_;
  double dt_;
  std::vector<double> w_[3];
};

/// Streams samples through the kernel: push sample k, get the smoothed sample k − L (value, rate,
/// acceleration). The first sample is held before the start; flush() holds the last one.
class StreamingSmoother {
 public:
  StreamingSmoother(const BsplineKernel& kernel, int dim);
  void reset(const Eigen::Ref<const VecX>& first);
  /// Returns true when value()/rate()/acceleration() hold a new output sample.
  bool push(const Eigen::Ref<const VecX>& x);
  /// Pushes the last sample again (call halfWidth() times at the end of a trajectory).
  bool flush();
  const VecX& value() const { return x_; }
  const VecX& rate() const { return v_; }
  const VecX& acceleration() const { return a_; }

 private:
  void output();
  const BsplineKernel& k_;
  int dim_, L_;
  MatX ring_;  // dim x (2L + 1)
  int head_ = 0;  // slot of the newest sample
  long count_ = 0;  // samples pushed since reset (the held start counts as L)
  VecX last_, x_, v_, a_;
};

/// Batch smoothing at one sample k ∈ [0, N): x_s, v_s, a_s of x[k] (the numbers smoothSamples gives
/// for k; resizes them: no allocation once they have the samples' size).
void smoothSample(const BsplineKernel& kernel, const std::vector<VecX>& x, int k, VecX& x_s, VecX& v_s, VecX& a_s);

/// The same over samples given by sample(i), i ∈ [0, N) (const VecX&): only i ∈ [k − L, k + L] ∩ [0, N)
/// are asked for, so a ring of the 2L + 1 newest samples serves it (solveIk). smoothSample is this:
/// the same sums in the same order, the same bits.
template <typename Sample>
void smoothSampleOf(const BsplineKernel& kernel, int N, int k, const Sample& sample, VecX& x_s, VecX& v_s, VecX& a_s) {
  const int L = kernel.halfWidth();
  const int dim = static_cast<int>(sample(k).size());
  x_s = VecX::Zero(dim);
  v_s = VecX::Zero(dim);
  a_s = VecX::Zero(dim);
  for (int j = -L; j <= L; ++j) {
    const VecX& x = sample(k - j < 0 ? 0 : k - j > N - 1 ? N - 1 : k - j);
    x_s += kernel.weight(0, j) * x;
    v_s += kernel.weight(1, j) * x;
    a_s += kernel.weight(2, j) * x;
  }
}

/// Batch smoothing of samples x[0..N−1] (each of size dim): writes x_s, v_s, a_s (size N each).
void smoothSamples(const BsplineKernel& kernel, const std::vector<VecX>& x, std::vector<VecX>& x_s,
                   std::vector<VecX>& v_s, std::vector<VecX>& a_s);

}  // namespace mrac::ik
