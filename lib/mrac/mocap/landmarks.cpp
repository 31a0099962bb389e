#include "mrac/mocap/landmarks.hpp"

#include <algorithm>
#include <cmath>

namespace mrac {

const char* landmarkName(Landmark l) {
  static const char* names[kLandmarkCount] = {"pelvis", "chest",      "head",    "r_shoulder", "r_elbow",
                                              "r_hand", "l_shoulder", "l_elbow", "l_hand",     "r_hip",
                                              "r_knee", "r_ankle",    "l_hip",   "l_knee",     "l_ankle"};
  return names[static_cast<int>(l)];
}

const char* taskModeName(TaskMode m) {
  switch (m) {
    case TaskMode::WholeBody: return "whole-body";
    case TaskMode::UpperBody: return "upper-body";
    case TaskMode::Auto: return "auto";
    case TaskMode::Stepping: return "stepping";
  }
  return "?";
}

bool parseTaskMode(const std::string& text, TaskMode& out) {
  for (TaskMode m : {TaskMode::WholeBody, TaskMode::UpperBody, TaskMode::Auto, TaskMode::Stepping})
    if (text == taskModeName(m)) {
      out = m;
      return true;
    }
  return false;
}

LandmarkTrack decimateLandmarks(const LandmarkMotion& m, double start, int max_frames, double max_rate) {
  LandmarkTrack t;
  const size_t n = static_cast<size_t>(m.frameCount());
  if (n == 0 || !(m.rate > 0) || max_frames < 1 || !(max_rate > 0)) return t;
  size_t stride = static_cast<size_t>(std::ceil(m.rate / max_rate - 1e-9));
  stride = std::max<size_t>({stride, 1, (n + static_cast<size_t>(max_frames) - 1) / static_cast<size_t>(max_frames)});
  t.start = start;
  t.rate = m.rate / static_cast<double>(stride);
  t.valid = m.frame(0).valid;
  t.p.reserve((n + stride - 1) / stride);
  for (size_t k = 0; k < n; k += stride) t.p.push_back(m.frame(static_cast<int>(k)).p);
  return t;
}

void LandmarkMotion::keepFirst(int n) {
  n = std::max(0, std::min(n, frameCount()));
  if (frame_source)
    frame_source = frame_source->prefix(n);
  else
    frames.resize(static_cast<size_t>(n));
}

void LandmarkMotion::releaseFrames() {
  std::vector<LandmarkFrame>().swap(frames);
  frame_source.reset();
}

std::vector<double> lowPassWeights(double sf) {
  if (!(sf > 0.1)) return {};
  const int half = static_cast<int>(std::ceil(3 * sf));
  std::vector<double> w(static_cast<size_t>(2 * half + 1));
  for (int d = -half; d <= half; ++d) w[static_cast<size_t>(d + half)] = std::exp(-0.5 * d * d / (sf * sf));
  return w;
}

}  // namespace mrac
