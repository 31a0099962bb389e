#include "mrac/ik/trajectory_smoothing.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mrac::ik {

namespace {
double binomial(int n, int k) {
  double r = 1;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}
double factorial(int n) {
  double r = 1;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}
// r-th derivative of the cardinal B-spline N_p at u (r < p).
double cardinalBspline(int p, int r, double u) {
  if (u <= 0 || u >= p + 1) return 0.0;
  double s = 0;
  const int k = p - r;
  for (int i = 0; i <= p + 1; ++i) {
    const double x = u - i;
    if (x <= 0) break;
    s += ((i % 2) ? -1.0 : 1.0) * binomial(p + 1, i) * std::pow(x, k);
  }
  return s / factorial(k);
}
}  // namespace

BsplineKernel::BsplineKernel(int degree, int knot_samples, double dt) : p_(degree), m_(knot_samples), dt_(dt) {
  if (degree < 3 || degree > 7)
    throw std::invalid_argument("B-spline smoothing: degree must be in [3, 7], got " + std::to_string(degree));
  if (knot_samples < 1)
    throw std::invalid_argument("B-spline smoothing: knot spacing must be at least 1 sample, got " +
                                std::to_string(knot_samples));
  if (!(dt > 0)) throw std::invalid_argument("B-spline smoothing: the sample period must be positive");
  L_ = (p_ + 1) * m_ / 2;
  for (int r = 0; r < 3; ++r) {
    w_[r].resize(2 * L_ + 1);
    for (int j = -L_; j <= L_; ++j) w_[r][j + L_] = dt_ * kernel(r, j * dt_);
  }
}

double BsplineKernel::kernel(int order, double t) const {
  const double h = m_ * dt_;
  return cardinalBspline(p_, order, t / h + 0.5 * (p_ + 1)) / std::pow(h, order + 1);
}

StreamingSmoother::StreamingSmoother(const BsplineKernel& kernel, int dim)
    : k_(kernel), dim_(dim), L_(kernel.halfWidth()), ring_(MatX::Zero(dim, 2 * kernel.halfWidth() + 1)),
      last_(VecX::Zero(dim)), x_(VecX::Zero(dim)), v_(VecX::Zero(dim)), a_(VecX::Zero(dim)) {}

void StreamingSmoother::reset(const Eigen::Ref<const VecX>& first) {
  for (int c = 0; c < ring_.cols(); ++c) ring_.col(c) = first;
  head_ = L_;  // slots 0..L hold the held start; the first real sample goes to slot L
  count_ = 0;
  last_ = first;
}

bool StreamingSmoother::push(const Eigen::Ref<const VecX>& x) {
  if (x.size() != dim_)
    throw std::invalid_argument("StreamingSmoother::push: expected a sample of size " + std::to_string(dim_) +
                                ", got " + std::to_string(x.size()));
  const int W = static_cast<int>(ring_.cols());
  if (count_ > 0) head_ = (head_ + 1) % W;
  ring_.col(head_) = x;
  last_ = x;
  ++count_;
  if (count_ <= L_) return false;
  output();
  return true;
}

bool StreamingSmoother::flush() {
  const int W = static_cast<int>(ring_.cols());
  head_ = (head_ + 1) % W;
  ring_.col(head_) = last_;
  ++count_;
  if (count_ <= L_) return false;
  output();
  return true;
}

// Output sample k − L where k is the newest: x_s = Σ_j w_j x_{k−L−j}, j ∈ [−L, L]; x_{k−L−j} sits at
// slot head − L − j (mod W).
void StreamingSmoother::output() {
  const int W = static_cast<int>(ring_.cols());
  x_.setZero();
  v_.setZero();
  a_.setZero();
  for (int j = -L_; j <= L_; ++j) {
    int slot = (head_ - L_ - j) % W;
    if (slot < 0) slot += W;
    const auto col = ring_.col(slot);
    x_ += k_.weight(0, j) * col;
    v_ += k_.weight(1, j) * col;
    a_ += k_.weight(2, j) * col;
  }
}

void smoothSample(const BsplineKernel& kernel, const std::vector<VecX>& x, int k, VecX& x_s, VecX& v_s, VecX& a_s) {
  smoothSampleOf(
      kernel, static_cast<int>(x.size()), k, [&x](int i) -> const VecX& { return x[i]; }, x_s, v_s, a_s);
}

void smoothSamples(const BsplineKernel& kernel, const std::vector<VecX>& x, std::vector<VecX>& x_s,
                   std::vector<VecX>& v_s, std::vector<VecX>& a_s) {
  const int N = static_cast<int>(x.size());
  x_s.assign(N, VecX());
  v_s.assign(N, VecX());
  a_s.assign(N, VecX());
  for (int k = 0; k < N; ++k) smoothSample(kernel, x, k, x_s[k], v_s[k], a_s[k]);
}

}  // namespace mrac::ik
