// Landmark motion: the hand-off between retargeting (mocap → robot-scaled semantic landmarks) and
// the constrained closed-loop IK (landmarks → robot joint motion).
//
// World frame of the robot: z up, ground z = 0, the subject facing +x at the first frame, feet
// centred on the origin; lengths already scaled from the human to the robot (metres).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mrac/spatial.hpp"

namespace mrac {

/// Semantic human landmarks (method.md §6). Order is fixed; names are the robot config's task_frames keys.
enum class Landmark : int {
  Pelvis = 0, Chest, Head,
  RShoulder, RElbow, RHand,
  LShoulder, LElbow, LHand,
  RHip, RKnee, RAnkle,
  LHip, LKnee, LAnkle,
  Count
};
constexpr int kLandmarkCount = static_cast<int>(Landmark::Count);

/// "pelvis", "chest", "head", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", ... "l_ankle".
const char* landmarkName(Landmark l);

struct LandmarkFrame {
  std::array<Vec3, kLandmarkCount> p;       // positions, world, robot scale
  std::array<Mat3, kLandmarkCount> R;       // orientations (meaningful for pelvis, chest, head, hands)
  std::array<bool, kLandmarkCount> valid{};  // false: the skeleton has no such landmark
};

struct LandmarkMotion {
  double rate = 0.0;  // frames per second
  std::vector<LandmarkFrame> frames;
  std::string source;  // clip file
};

}  // namespace mrac
