#include "mrac/mocap/landmarks.hpp"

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

}  // namespace mrac
