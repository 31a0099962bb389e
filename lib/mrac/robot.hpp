// A robot = compiled Model + the robot config (docs/robot-config.md) resolved against it.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mrac/model.hpp"

namespace mrac {

/// A config that does not fit its model: names the config file, the field and the fault.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Capsule {
  std::string link;
  Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero();  // segment end points in the link frame
  double radius = 0.0;
};

struct FootConfig {
  std::string link, ankle_frame, sole_frame;
  std::vector<Eigen::Vector2d> sole_polygon;  // in the sole frame, counter-clockwise
  std::vector<std::string> leg_joints;  // hip → ankle
};

struct RobotConfig {
  std::string source;  // the config file (for messages)
  std::string name;
  std::string urdf;  // as written in the config: relative to the config file, or package://PKG/PATH
  std::string urdf_source;  // where to get a package:// URDF that is missing (free text, for the message)
  std::string base_link;
  std::vector<FrameDescription> extra_frames;
  FootConfig feet[2];  // 0 = right, 1 = left
  std::vector<std::pair<std::string, std::string>> task_frames;  // landmark → frame
  std::vector<std::pair<std::string, std::string>> landmark_map;  // landmark → mocap joint (retargeting override)
  std::vector<std::pair<std::string, double>> standing_posture;  // joint → angle
  std::vector<Capsule> capsules;
  std::vector<std::pair<std::string, std::string>> collision_ignore;
  std::vector<std::string> ik_locked_joints;  // upper-body joints the IK holds at the standing posture
  // The support margin as a fraction of the shortest sole's length (config support_margin_fraction,
  // docs/robot-config.md); 0: none given, the filter's absolute default (kDefaultSupportMargin).
  double support_margin_fraction = 0.0;
  Vec6 torso_kp = Vec6::Constant(400.0), torso_kv = Vec6::Constant(40.0);
  double upper_body_kp = 400.0, upper_body_kv = 40.0;
  std::map<std::string, std::pair<double, double>> upper_body_joint_gains;  // joint → (kp, kv)
  // Config "ik": IK bounds and task weights by name (mrac/ik/ik_settings.hpp), applied over IkOptions'
  // defaults by the pipeline (ikOptionsFor); empty: the defaults.
  std::vector<std::pair<std::string, double>> ik_settings;
};

enum Side { kRight = 0, kLeft = 1 };

struct ResolvedFoot {
  int body = -1;  // moving body of the foot link
  int link_frame = -1;  // frame ids
  int ankle_frame = -1;
  int sole_frame = -1;
  std::vector<int> leg_joints;  // actuated-joint indices, hip → ankle
  // Indices into leg_joints, resolved once (buildRobot): the knee is the first joint whose name holds
  // "knee" (any case), else the middle one; the hip, of the joints before the knee, the one whose axis
  // is the most lateral standing (the hip pitch, the last on a tie), whatever the joint order.
  int knee = -1, hip = -1;
};

struct ResolvedCapsule {
  int frame = -1;  // the link's frame
  int body = -1;
  Vec3 p0_B, p1_B;  // end points in the body frame
  double radius = 0.0;
};

/// The support margin when neither the robot config nor the user gives one [m] (docs/filter.md step 5).
constexpr double kDefaultSupportMargin = 0.015;

/// The support margin this robot's config asks for: support_margin_fraction times the length of its
/// shortest sole (the extent of the sole polygon along the sole's x axis), or kDefaultSupportMargin
/// when the config gives no fraction.
double robotSupportMargin(const RobotConfig& config);

/// The IK's velocity bound for a joint whose URDF has no velocity limit [rad/s] (docs/ik.md).
constexpr double kFallbackVelocityLimit = 10.0;

struct Robot {
  Model model;
  RobotConfig config;
  ResolvedFoot feet[2];
  std::vector<std::pair<std::string, int>> task_frames;  // landmark → frame id
  std::vector<ResolvedCapsule> capsules;
  std::vector<std::pair<int, int>> capsule_pairs;  // pairs checked for self-collision (indices into capsules)
  VecX standing_q;  // standing posture, soles flat on z = 0, feet centred on the origin
  VecX ub_kp, ub_kv;  // per actuated joint (legs included; used for the upper body)
  std::vector<char> ik_locked;  // per actuated joint: held by the IK at standing_q (config ik_locked_joints)
  // Per actuated joint: the speed the IK and the smoothing keep to, the URDF velocity limit or, where
  // the URDF gives none (model.velocity_limit infinite), kFallbackVelocityLimit. The feasibility check
  // judges against the URDF's limits only.
  std::vector<double> velocity_bound;

  int taskFrame(const std::string& landmark) const;  // -1 when absent
};

/// Adds the config's extra frames and base link to `desc`, compiles, and resolves every name the
/// config uses. Throws ModelError for a bad model and ConfigError for a config that does not fit.
Robot buildRobot(ModelDescription desc, const RobotConfig& config);

}  // namespace mrac
