// Exports of a recorded output for other tools (docs/formats.md "Exports"), read by `mrac export`:
//   npz     GMR-style motion file for RL imitation (export_npz.cpp)
//   mujoco  MuJoCo qpos / qvel in MuJoCo's conventions for the MJCF written beside (export_mujoco.cpp)
//   ros2    trajectory_msgs/msg/JointTrajectory YAML, the base as a nav_msgs/msg/Path YAML (export_ros2.cpp)
// All take the output resampled to the export's rate (ExportMotion, export_motion.cpp), the lead-in
// from standing and the return to standing kept, their times recorded (clip_start, usable_until).
#pragma once

#include <string>
#include <vector>

#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/clip_result.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac::formats {

/// The highest export rate: 1 kHz (the closed loop's control rate); --fps above it is refused.
constexpr double kMaxExportFps = 1000.0;

/// The output at the export's rate: the rows of the recorded q, v, a, tau (model joint order, base as
/// docs/notation.md), resampled. Joints, base position and every velocity, acceleration and torque
/// linearly, the base quaternion by slerp; the base parts of v, a, tau (body coordinates) are
/// interpolated in world-aligned coordinates and expressed again in the interpolated base frame. A row
/// at one of the recorded samples is that sample exactly.
struct ExportMotion {
  double fps = 0;  // Hz of the rows
  double source_rate = 0;  // the recorded output's control rate
  double lead_in = 0;  // s of output before the clip's first frame
  double clip_start = 0;  // output time of the clip's first frame (the report's trajectory.clip_start_s)
  double usable_until = 0;  // the report's usable_until_s: do not play past it when it is before the end
  double clip_end = 0;  // output time of the clip's last frame followed (0: unknown)
  bool stopped = false;  // the output leaves the clip at usable_until and is brought to rest
  bool clip_only = false;  // cut to [clip_start, usable_until] (cutToClip)
  std::vector<std::string> joint_names;  // model joint order (the recorded joint_names)
  Table time{1}, q, v, a, tau;  // T × 1, nq, nv, nv, nv

  int frames() const { return time.rows(); }
};

/// `fps` 0: the recorded rate. Throws std::invalid_argument when fps is outside (0, kMaxExportFps] or
/// not finite, or the output has no steps or tables of the wrong width.
ExportMotion exportMotion(const ClipResult& r, const FeasibilityReport& rep, double fps = 0);

/// Keeps the rows from clip_start to usable_until (within a microsecond): the clip alone, without the
/// lead-in from standing and the return to standing (the first row is then not at rest). The times
/// stay output times. Throws std::invalid_argument when no row is left (an output that ends moving:
/// usable_until 0).
void cutToClip(ExportMotion& m);

/// GMR-style .npz (docs/formats.md "npz"): fps, root_pos, root_rot (x y z w), dof_pos, dof_names,
/// local_body_pos, local_body_rot, link_body_list, joint_vel, root_lin_vel, root_ang_vel (world),
/// time, clip_start, usable_until, clip_end, meta (JSON). Bodies: every URDF link of the robot in model
/// order. Throws OutputError naming `path`.
void writeGmrNpz(const std::string& path, const Robot& robot, const ExportMotion& m);

/// The MJCF of the mujoco export: the robot's configured description as MuJoCo reads it (free joint
/// "root", joint limits, a floor and the sole corner geoms, as `mrac verify` simulates it).
std::string exportMjcf(const RobotFiles& files);
/// The joints of an MJCF in qpos order: the <joint> and <freejoint> elements inside <worldbody> in
/// document order (MuJoCo numbers bodies depth-first in document order, a body's joints in order),
/// each with the body it is in. Comments are skipped; <include> is not followed (refused), nor are
/// joint types set by default classes (a joint without `type` is a hinge). Throws ModelError naming
/// `source` for a ball joint, an <include> inside <worldbody> or malformed tags.
struct MjcfJoint {
  std::string name, type, body;  // type: free, hinge, slide
};
std::vector<MjcfJoint> mjcfJoints(const std::string& mjcf, const std::string& source);

/// Our joint for each of an MJCF's 1-DoF joints, in its qpos order: the same name, else the name with
/// "_joint" added or removed (MuJoCo Menagerie's H1 drops URDF's suffix). Throws ModelError naming
/// `source` when the first joint is not a free joint on our base link, a joint has no match, or one
/// of our joints is not in the MJCF.
std::vector<int> mjcfJointMap(const std::vector<MjcfJoint>& joints, const Model& model, const std::string& source);

/// .npz of MuJoCo's qpos (T × 7 + nj: x y z qw qx qy qz, joints in MJCF order), qvel (T × 6 + nj:
/// linear velocity in world coordinates, angular velocity in body coordinates), qacc, qfrc_actuator,
/// time, fps, joint_names (the MJCF's, in qpos order), model_joint_names (ours, the same order), mjcf
/// (the MJCF's file name), clip_start, usable_until, clip_end. `write_mjcf`: the MJCF text is written
/// at `mjcf_path` too (the MJCF mrac writes); else `mjcf_path` is the user's MJCF, only read. Throws
/// OutputError naming the file; ModelError when the MJCF's joints are not the model's.
void writeMujocoExport(const std::string& npz_path, const std::string& mjcf_path, const std::string& mjcf,
                       const Model& model, const ExportMotion& m, bool write_mjcf = true);

/// trajectory_msgs/msg/JointTrajectory as YAML at `path` (joint_names in model order, one point per
/// row with positions, velocities, accelerations, effort and time_from_start {sec, nanosec}); the
/// floating base as nav_msgs/msg/Path YAML at `base_path` (frame "world", stamps = time from the
/// start). Both begin with '#' comment lines (the robot, the rate, clip_start, usable_until). Throws
/// OutputError naming the file.
void writeRos2Trajectory(const std::string& path, const std::string& base_path, const std::string& robot_name,
                         const ExportMotion& m);

/// The export formats by name: npz, mujoco, ros2.
const std::vector<std::string>& exportFormats();
/// An export's default file beside an output NAME.h5: NAME.npz, NAME.mujoco.npz, NAME.ros2.yaml. Throws
/// std::invalid_argument for another format.
std::string exportPathBeside(const std::string& h5, const std::string& format);
/// Every file an export at `out` writes: `out`, and beside it the MJCF (mujoco, unless `given_mjcf`: the
/// user's is only read) or the base path (ros2), each with `out`'s extension replaced (.xml,
/// .base_path.yaml).
std::vector<std::string> exportFiles(const std::string& out, const std::string& format, bool given_mjcf = false);
/// Writes the `format` export of `m` at `out` (and the files beside it, exportFiles), each atomically.
/// mujoco: the MJCF made from the robot's files (`robot_arg`, `urdf` as loadRobot takes them), or the
/// joint order of `given_mjcf` (a file, only read). Returns what else it wrote, for a message (", MJCF
/// X.xml"; empty for npz). Throws OutputError naming a file that cannot be written, ModelError for an
/// MJCF that is not the robot's, std::invalid_argument for an unknown format.
std::string writeExport(const std::string& format, const std::string& out, const Robot& robot,
                        const std::string& robot_arg, const std::string& urdf, const ExportMotion& m,
                        const std::string& given_mjcf = "");

/// A number as the YAML exports write it: the shortest text that reads back as the same double,
/// always with a '.' in the mantissa and a signed exponent (YAML 1.1 floats, as PyYAML and so
/// `ros2 topic pub` read them: "1e-05" would be a string there): "1.0e-05", "2.0", ".nan".
std::string yamlNumber(double x);

}  // namespace mrac::formats
