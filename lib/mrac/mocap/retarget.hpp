// Retargeting: a human SkeletonMotion (metres, source axes, any joint naming) + a Robot →
// LandmarkMotion (landmarks.hpp: robot world, robot scale). docs/mocap.md states the conventions.
//
// Built once per clip and robot (RetargetModel, immutable), then applied frame by frame
// (retargetFrame: no allocation, needs no other frame):
//   1. names: each landmark is a skeleton joint, from the built-in naming table that matches the most
//      joint names (CMU ASF, cgspeed DAZ, Mixamo, LAFAN1, cgspeed MotionBuilder, C3D joint centres,
//      SMPL, Bandai-Namco, Xsens MVN), overridden by the robot config's landmark_map, overridden by the clip's
//      skeleton map (RetargetOptions::skeleton_map, mrac --skeleton-map), overridden by
//      RetargetOptions::landmark_map;
//   2. normalisation, one rigid map N fixed at the reference frame r: source axes → z up (Y up: Rx(+90°);
//      the recorded up axis, or the other one if only that leaves the skeleton upright),
//      heading (facing f = l × z along +x, l = left − right of the hip line plus the shoulder line,
//      horizontal), ground (lowest foot joint at z = 0), feet centred (ankle midpoint at x = y = 0);
//      H_l(t) = N · X_W,l(t) is the human landmark placement in that world;
//   3. scale and robot geometry, with P_l, R°_l the robot's standing landmark placements and
//      s = (robot thigh + shank) / (human thigh + shank):
//        pelvis  p = P_pelvis + s (H_pelvis(t) − H_pelvis(r))            (height and sway by leg length)
//        ankles  p = P_ankle + s (H_ankle(t) − H_ankle(r))
//        chest   p = p_pelvis + R_chest(t) R°_chestᵀ (P_chest − P_pelvis)  (robot torso, human chest motion)
//        head    p = p_chest + R_head(t) R°_headᵀ (P_head − P_chest)
//        shoulders p = p_chest + R_chest(t) R°_chestᵀ (P_shoulder − P_chest); hips likewise on the pelvis
//        elbows  p = p_shoulder + L_upper_arm · unit(H_elbow(t) − H_shoulder(t))   (robot lengths,
//        hands   p = p_elbow + L_forearm · unit(H_hand(t) − H_elbow(t))              human directions)
//        knees   two-link (robot thigh, shank) between hip and ankle, bending towards the human knee;
//   4. orientations R_l(t) = R_H,l(t) C_l with C_l = R_H,l(r)ᵀ R°_l: the reference pose maps onto the
//      robot's standing frames (meaningful for pelvis, chest, head and hands).
// At the reference frame every landmark but the elbows, hands and knees is exactly the robot's standing
// one. The skeleton must stand upright there (trunk and legs within 60° of vertical).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mrac/mocap/contact_phases.hpp"
#include "mrac/mocap/landmarks.hpp"
#include "mrac/mocap/skeleton_motion.hpp"
#include "mrac/robot.hpp"

namespace mrac {

/// A built-in skeleton naming: landmark → joint name (nullptr: the skeleton has no such joint).
struct SkeletonNaming {
  const char* name;
  const char* source;  // the convention, for listings (mrac formats) and docs
  std::array<const char*, kLandmarkCount> joints;
};
/// In the order tried (the first of those matching the most landmarks is chosen): "cmu-asf",
/// "cgspeed-daz", "mixamo", "lafan1", "cgspeed-motionbuilder", "c3d-markers", "smpl", "bandai-namco",
/// "xsens-mvn". A joint has a table's name when the two are equal ignoring case; besides, a table name
/// "ns:rest" also names a joint "ns<digits>:rest" (Mixamo's mixamorig1:Hips ...), and a table name
/// without ':' a joint "anything:rest" (an exporter's namespace, e.g. Character1:Hips).
const std::vector<SkeletonNaming>& skeletonNamings();

/// Whether the skeleton joint named `joint` has the table (or map) name `name` (skeletonNamings).
bool jointHasName(const std::string& joint, const std::string& name);

/// A clip's skeleton map (mrac --skeleton-map FILE; formats/mrac/formats/skeleton_map.hpp reads it):
/// per landmark the joint names to try, the first the skeleton has wins.
struct SkeletonMapEntry {
  std::string landmark;  // a landmark name (landmarkName)
  std::vector<std::string> joints;  // candidates, in order
  long line = 0;  // where the file gives it (messages), 0: unknown
};
struct SkeletonMap {
  std::string source;  // the file (messages)
  std::vector<SkeletonMapEntry> entries;
  bool empty() const { return entries.empty(); }
};

struct RetargetOptions {
  std::vector<std::pair<std::string, std::string>> landmark_map;  // landmark → joint, over everything else
  SkeletonMap skeleton_map;  // the clip's map: over the tables and the robot config's landmark_map
  int reference_frame = 0;  // the neutral pose (normalisation, offsets, anchors), counted from the
                            // first frame kept (after the frames trim_start drops)
  bool trim_start = true;  // drop a leading T-pose and conversion artefacts (detectClipStart)
  bool pelvis_over_feet = false;  // pelvis sway measured from the human's current ankle midpoint
                                  // (horizontally) instead of the world: steps and walks become
                                  // upper-body motion over fixed feet
  std::optional<UpAxis> up;  // the source's up axis; unset: motion.units.up, or the other axis when
                             // only that one leaves the skeleton upright at the reference frame
  TaskMode tasks = TaskMode::WholeBody;  // landmarks.hpp; the CLI's default is auto
  ContactOptions contacts;  // the actor's contact phases (LandmarkMotion::actor_contacts)
  double foot_travel_threshold = 0.08;  // m, robot scale: auto chooses upper-body when an ankle of the
                                        // actor moves farther than this horizontally from where it stood
                                        // at the reference frame (standing clips: ≤ 4 cm, docs/mocap.md)
  double upper_body_crouch = 0.03;  // m: upper-body mode keeps the pelvis this far below its standing
                                    // height or lower (knee room for the filter's torso shifts)
};

/// Everything fixed for one clip and one robot.
struct RetargetModel {
  std::string naming;  // the table used, then "+skeleton-map" and "+overrides" when a skeleton map or a
                       // landmark_map gave some joints; "skeleton-map" when the map gave every landmark
  std::array<int, kLandmarkCount> joint;  // skeleton joint of each landmark, -1: none (head only)
  int first_frame = 0;  // leading frames dropped (T-pose, artefacts); retarget() starts here
  int reference_frame = 0;  // absolute frame index of the reference pose
  UpAxis up = UpAxis::Y;  // the source's up axis used
  std::string up_origin;  // "option", "recorded" (motion.units.up) or "detected"
  Pose N;  // source coordinates → normalised human world
  std::array<Pose, kLandmarkCount> robot_standing;  // P_l, R°_l
  std::array<Mat3, kLandmarkCount> C;  // orientation offsets R_H,l(r)ᵀ R°_l
  std::array<Vec3, kLandmarkCount> rigid;  // robot torso vectors in their rotating frame (chest, head, shoulders, hips)
  Vec3 human_pelvis_ref = Vec3::Zero();
  std::array<Vec3, 2> human_ankle_ref{Vec3::Zero(), Vec3::Zero()};  // [right, left]
  // Segment lengths (metres), [right, left]; human from the rest pose, robot from its standing posture.
  std::array<double, 2> human_upper_arm{}, human_forearm{}, human_thigh{}, human_shank{};
  std::array<double, 2> robot_upper_arm{}, robot_forearm{}, robot_thigh{}, robot_shank{};
  double leg_scale = 1.0;  // s
  bool pelvis_over_feet = false;
  // Task mode (landmarks.hpp). Upper-body: every human landmark is mapped by G_r G(t)⁻¹ before the
  // steps above, G(t) = the actor's trunk heading (horizontal pelvis position, pelvis yaw) at t, G_r
  // at the reference frame: the actor's travel and turns are removed, the motion relative to the trunk
  // (and the pelvis height and tilt) kept.
  TaskMode tasks = TaskMode::WholeBody;  // resolved (never Auto)
  TaskMode tasks_requested = TaskMode::WholeBody;
  std::string tasks_reason;
  Vec3 heading_ref_p = Vec3::Zero();  // G_r: horizontal pelvis position and yaw at the reference
  double heading_ref_yaw = 0.0;
  double actor_foot_travel = 0.0;  // m, robot scale (s times the human's)
  double actor_foot_travel_at = 0.0;  // s after the first frame kept
  double actor_turn = 0.0;  // rad: largest |yaw(t) − yaw_r| of the trunk heading
  double upper_body_crouch = 0.0;  // m (RetargetOptions)
};

/// Per-thread workspace of retargetFrame.
struct RetargetData {
  explicit RetargetData(const SkeletonMotion& motion) : X(motion.joints.size()) {}
  std::vector<Pose> X;  // skeleton FK
  std::array<Pose, kLandmarkCount> H;  // normalised human landmark placements
};

/// The first frame of a clip's real motion, given the landmark joints (RetargetModel::joint): leading
/// frames are dropped while they are a T-pose (both arms straight, within 20° of horizontal against the
/// chest–pelvis line, and pointing out along the shoulder line), and after a T-pose while a
/// conversion artefact follows: a frame starts the motion when the largest landmark acceleration
/// (second difference) over the next max(3, 0.05 s) frames stays below 150 m/s² (human scale). At most
/// the first second is searched; without a calm window only the T-pose frames are dropped. A clip that
/// does not start with a T-pose is kept whole. Never drops every frame.
int detectClipStart(const SkeletonMotion& motion, const std::array<int, kLandmarkCount>& joint);

/// Throws MocapError (no joint for a landmark: naming the tables tried and the skeleton's closest
/// joints; a bad override; a reference frame out of range; a skeleton that is not upright at the
/// reference frame) or ConfigError (a robot without the task frames retargeting needs). A skeleton map
/// entry that is not a landmark, or none of whose joints the skeleton has, throws MocapError naming the
/// map's file and line.
RetargetModel makeRetargetModel(const SkeletonMotion& motion, const Robot& robot, const RetargetOptions& options = {});

/// The actor's trunk heading yaw: of the pelvis landmark's robot-frame orientation R (R_H,pelvis C), from
/// its forward axis and its left axis turned forward (horizontal parts summed), so that a bow (pitch) or
/// a side bend (roll) of the pelvis does not change it.
double trunkHeadingYaw(const Mat3& R_pelvis);

/// One frame: writes every field of `out`.
void retargetFrame(const RetargetModel& model, RetargetData& data, const SkeletonMotion& motion, int frame,
                   LandmarkFrame& out);

/// The whole clip. Its actor_contacts: detectContacts (options.contacts) on the actor's feet, per foot
/// the heel (the ankle joint) and the toe (of the joints below the ankle, the one farthest from it in the
/// rest pose: a toe joint or end site; the ankle itself when there is none), in the normalised human
/// world (z up, metres, human scale), over the frames kept (from first_frame).
/// `on_demand` (issue 18): the frames are not made here but as they are asked for
/// (LandmarkMotion::frame_source: the same frames; `motion` must then outlive the result and its
/// copies); not for the stepping mode, whose planning reads the whole clip.
LandmarkMotion retarget(const SkeletonMotion& motion, const Robot& robot, const RetargetOptions& options = {},
                        bool on_demand = false);

}  // namespace mrac
