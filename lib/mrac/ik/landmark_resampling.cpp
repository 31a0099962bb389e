#include "mrac/ik/landmark_resampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mrac/kinematics.hpp"
#include "mrac/robot.hpp"

namespace mrac::ik {

namespace {
Mat3 slerp(const Mat3& A, const Mat3& B, double s) {
  const Eigen::Quaterniond qa(A), qb(B);
  return qa.slerp(s, qb).toRotationMatrix();  // Eigen's slerp takes the shortest arc
}
double minimumJerk(double x) {
  x = std::min(1.0, std::max(0.0, x));
  return x * x * x * (10 - 15 * x + 6 * x * x);
}
}  // namespace

LandmarkInterpolator::LandmarkInterpolator(const LandmarkMotion& motion, const LandmarkFrame& start, double lead_in,
                                           double lead_out)
    : LandmarkInterpolator(motion, start, Ends{lead_in, 0.0, lead_out}) {}

LandmarkInterpolator::LandmarkInterpolator(const LandmarkMotion& motion, const LandmarkFrame& start, const Ends& e)
    : motion_(motion), start_(start), lead_in_(std::max(0.0, e.lead_in)), lead_out_(std::max(0.0, e.lead_out)) {
  if (motion.frameCount() == 0) throw std::invalid_argument(motion.source + ": landmark motion has no frames");
  if (!(motion.rate > 0)) throw std::invalid_argument(motion.source + ": landmark motion rate must be positive");
  clip_ = (motion.frameCount() - 1) / motion.rate;
  ramp_ = motion.frameCount() >= 2 ? std::clamp(e.ramp, 0.0, lead_in_) : 0.0;
  if (e.return_to_start) {
    leadOutAt(clip_ + lead_out_, end_);
    double need = 0;
    for (int l = 0; l < kLandmarkCount; ++l) {
      if (!end_.valid[l] || !start_.valid[l]) continue;
      need = std::max(need, (end_.p[l] - start_.p[l]).norm() / e.return_speed);
      need = std::max(need, log3(end_.R[l] * start_.R[l].transpose()).norm() / e.return_angular_speed);
    }
    return_ = std::clamp(1.875 * need, e.return_min, std::max(e.return_min, e.return_max));
    hold_ = std::max(0.0, e.hold);
  }
  duration_ = lead_in_ + clip_ + lead_out_ + return_ + hold_;
}

void LandmarkInterpolator::clipAt(double tau, LandmarkFrame& out) const {
  const int n = motion_.frameCount();
  const double u = std::min(std::max(tau * motion_.rate, 0.0), static_cast<double>(n - 1));
  int i = std::min(static_cast<int>(std::floor(u)), std::max(0, n - 2));
  const double s = n == 1 ? 0.0 : u - i;
  const int i1 = std::min(i + 1, n - 1);
  const LandmarkFrame& a = motion_.frame(i);
  const LandmarkFrame& b = motion_.frame(i1);
  const LandmarkFrame* before = i > 0 ? &motion_.frame(i - 1) : nullptr;
  const LandmarkFrame* after = i + 2 < n ? &motion_.frame(i + 2) : nullptr;
  for (int l = 0; l < kLandmarkCount; ++l) {
    out.valid[l] = a.valid[l] && b.valid[l];
    if (!out.valid[l]) {
      out.p[l] = a.p[l];
      out.R[l] = a.R[l];
      continue;
    }
    const Vec3& P1 = a.p[l];
    const Vec3& P2 = b.p[l];
    const Vec3 P0 = (before && before->valid[l]) ? before->p[l] : Vec3(2 * P1 - P2);
    const Vec3 P3 = (after && after->valid[l]) ? after->p[l] : Vec3(2 * P2 - P1);
    const double s2 = s * s, s3 = s2 * s;
    out.p[l] = 0.5 * (2 * P1 + (P2 - P0) * s + (2 * P0 - 5 * P1 + 4 * P2 - P3) * s2 + (3 * P1 - P0 - 3 * P2 + P3) * s3);
    out.R[l] = slerp(a.R[l], b.R[l], s);
  }
}

// p = P + v T φ(u) from frame b with the rate of segment a → b (a, b adjacent frames), u ∈ [0, 1].
namespace {
double decay(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u - u * u * u + 0.5 * u * u * u * u;
}
}  // namespace

void LandmarkInterpolator::leadOutAt(double tau, LandmarkFrame& out) const {
  const int n = motion_.frameCount();
  if (n < 2 || lead_out_ <= 0) {
    clipAt(clip_, out);
    return;
  }
  const double phi = lead_out_ * decay((tau - clip_) / lead_out_);
  const LandmarkFrame& a = motion_.frame(n - 2);
  const LandmarkFrame& b = motion_.frame(n - 1);
  for (int l = 0; l < kLandmarkCount; ++l) {
    out.valid[l] = b.valid[l];
    out.p[l] = b.p[l];
    out.R[l] = b.R[l];
    if (!b.valid[l] || !a.valid[l]) continue;
    out.p[l] += (b.p[l] - a.p[l]) * motion_.rate * phi;
    out.R[l] = exp3(log3(b.R[l] * a.R[l].transpose()) * motion_.rate * phi) * b.R[l];
  }
}

void LandmarkInterpolator::rampAt(double tau, LandmarkFrame& out) const {  // τ ∈ [−T_r, 0]
  const LandmarkFrame& a = motion_.frame(0);
  const LandmarkFrame& b = motion_.frame(1);
  const double phi = ramp_ * decay(-tau / ramp_);
  for (int l = 0; l < kLandmarkCount; ++l) {
    out.valid[l] = a.valid[l];
    out.p[l] = a.p[l];
    out.R[l] = a.R[l];
    if (!a.valid[l] || !b.valid[l]) continue;
    out.p[l] -= (b.p[l] - a.p[l]) * motion_.rate * phi;
    out.R[l] = exp3(-log3(b.R[l] * a.R[l].transpose()) * motion_.rate * phi) * a.R[l];
  }
}

void LandmarkInterpolator::at(double t, LandmarkFrame& out) const {
  const double tau = t - lead_in_;
  if (return_ > 0 && t > returnStart()) {  // back to the start frame, then held
    const double sg = minimumJerk((t - returnStart()) / return_);
    for (int l = 0; l < kLandmarkCount; ++l) {
      out.valid[l] = end_.valid[l];
      out.p[l] = end_.p[l];
      out.R[l] = end_.R[l];
      if (!end_.valid[l] || !start_.valid[l]) continue;
      out.p[l] = (1 - sg) * end_.p[l] + sg * start_.p[l];
      out.R[l] = slerp(end_.R[l], start_.R[l], sg);
    }
    return;
  }
  if (tau > clip_ && lead_out_ > 0 && motion_.frameCount() >= 2) {
    leadOutAt(tau, out);
    return;
  }
  if (t >= lead_in_ || lead_in_ <= 0) {
    clipAt(tau, out);
    return;
  }
  const double blend = lead_in_ - ramp_;  // the blend from the start frame ends where the ramp begins
  if (ramp_ > 0)
    rampAt(std::max(tau, -ramp_), out);
  else
    clipAt(0.0, out);
  if (t >= blend) return;
  const double sg = blend > 0 ? minimumJerk(t / blend) : 1.0;
  for (int l = 0; l < kLandmarkCount; ++l) {
    if (!out.valid[l] || !start_.valid[l]) continue;
    out.p[l] = (1 - sg) * start_.p[l] + sg * out.p[l];
    out.R[l] = slerp(start_.R[l], out.R[l], sg);
  }
}

void smoothLandmarksInPlace(LandmarkMotion& motion, double sigma) {
  const int n = motion.frameCount();
  const std::vector<double> w = lowPassWeights(sigma * motion.rate);  // σ in frames
  if (w.empty() || n < 2) return;
  if (motion.frame_source) {  // frames made on demand: low-passed as they are made
    motion.frame_source = motion.frame_source->lowPassed(w);
    return;
  }
  const int half = static_cast<int>(w.size() / 2);
  // The input frames i − half .. i, kept before frame i is overwritten (frames past i are still the
  // input): a ring of half + 1 frames whatever the clip's length.
  const int ring_size = std::min(n, half + 1);
  std::vector<LandmarkFrame> ring(static_cast<size_t>(ring_size));
  for (int i = 0; i < n; ++i) {
    ring[static_cast<size_t>(i % ring_size)] = motion.frames[static_cast<size_t>(i)];
    auto input = [&](int j) -> const LandmarkFrame& {
      return j <= i ? ring[static_cast<size_t>(j % ring_size)] : motion.frames[static_cast<size_t>(j)];
    };
    lowPassFrame(input, n, i, w, motion.frames[static_cast<size_t>(i)]);
  }
}

LandmarkMotion smoothLandmarks(const LandmarkMotion& motion, double sigma) {
  LandmarkMotion out = motion;
  smoothLandmarksInPlace(out, sigma);
  return out;
}

LandmarkFrame robotLandmarks(const Robot& robot, const Eigen::Ref<const VecX>& q) {
  const Model& m = robot.model;
  Data d(m);
  forwardKinematics(m, d, q);
  LandmarkFrame f;
  for (int l = 0; l < kLandmarkCount; ++l) {
    f.valid[l] = false;
    f.p[l].setZero();
    f.R[l].setIdentity();
    const int id = robot.taskFrame(landmarkName(static_cast<Landmark>(l)));
    if (id < 0) continue;
    const Pose X = framePlacement(m, d, id);
    f.p[l] = X.p;
    f.R[l] = X.R;
    f.valid[l] = true;
  }
  return f;
}

}  // namespace mrac::ik
