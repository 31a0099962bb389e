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
  const size_t n = m.frames.size();
  if (n == 0 || !(m.rate > 0) || max_frames < 1 || !(max_rate > 0)) return t;
  size_t stride = static_cast<size_t>(std::ceil(m.rate / max_rate - 1e-9));
  stride = std::max<size_t>({stride, 1, (n + static_cast<size_t>(max_frames) - 1) / static_cast<size_t>(max_frames)});
  t.start = start;
  t.rate = m.rate / static_cast<double>(stride);
  t.valid = m.frames[0].valid;
  t.p.reserve((n + stride - 1) / stride);
  for (size_t k = 0; k < n; k += stride) t.p.push_back(m.frames[k].p);
  return t;
}

}  // namespace mrac
