// Skeleton motion: the common in-memory form of every mocap reader (BVH, ASF/AMC; later C3D-derived
// skeletons, SMPL, robot-joint CSV) and the input of retargeting (docs/mocap.md).
//
// Plain data in SI units. A tree of joints in a parent-before-child order (joint 0 = the root); each
// joint has a rest offset from its parent (metres, parent frame), and per frame a local rotation and,
// for the joints whose translation is animated (the root; Bandai-Namco animates every joint), a local
// translation that replaces the rest offset. Forward kinematics (skeleton_kinematics.hpp):
//
//   X_W,j(f) = X_W,parent(j)(f) · [ R_j(f) | t_j(f) ],   t_j(f) = offset_j, or the animated translation
//
// The axes are the source file's (BVH and CMU are Y up); `units` records what the reader found and
// converted. Lengths are already metres: a reader converts them once.
#pragma once

#include <array>
#include <cassert>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrac/row_spill.hpp"
#include "mrac/spatial.hpp"

namespace mrac {

/// A mocap input that cannot be read: names the file and the line (0 when not about one line).
/// The message is "file:line: what" (or "file: what").
class MocapError : public std::runtime_error {
 public:
  MocapError(const std::string& file, long line, const std::string& what);
  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  std::string file_;
  long line_;
};

enum class UpAxis { Y, Z };

/// What the reader knew or guessed about the source's units and axes.
struct SkeletonUnits {
  double metres_per_unit = 1.0;  // one source length unit in metres (already applied to the data)
  std::string length_unit = "m";  // "m", "cm", "mm", "inch", "cmu" (1/0.45 inch) or "x<factor>"
  std::string length_origin;  // "declared" (ASF :units), "option" (the caller said) or "guessed" (BVH size)
  UpAxis up = UpAxis::Y;  // the source's vertical axis
};

/// BVH channel kinds (the source layout, kept so a writer can reproduce it).
enum class Channel : unsigned char { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };
const char* channelName(Channel c);
inline bool isRotation(Channel c) { return c >= Channel::Xrotation; }
inline int channelAxis(Channel c) { return static_cast<int>(c) % 3; }  // 0 = x, 1 = y, 2 = z

struct SkeletonJoint {
  std::string name;
  int parent = -1;  // index of the parent joint (< this joint's index), -1 for the root
  Vec3 offset = Vec3::Zero();  // rest translation from the parent joint, metres, parent frame
  bool end_site = false;  // a leaf marker with no motion of its own (BVH End Site, ASF bone tip)
  int track = -1;  // index of this joint's animated translation in a frame; -1 = fixed offset
  std::vector<Channel> channels;  // the source's channel layout (BVH); empty when the source had none
};

struct SkeletonMotion {
  std::string source;  // the file the motion came from (for messages)
  double rate = 0.0;  // frames per second
  SkeletonUnits units;
  std::vector<SkeletonJoint> joints;
  int num_tracks = 0;  // joints with an animated translation
  int num_frames = 0;
  // The frames in memory: frame f (≥ spilled_frames) at f − spilled_frames.
  std::vector<Eigen::Quaterniond> rotations;  // frames × joints, frame-major: R_parent,j (unit)
  std::vector<Vec3> translations;  // frames × num_tracks, frame-major, metres
  // Spilled (issue 18: a long clip's frames not held in memory): frames [0, spilled_frames) are in
  // `spill`, a row each of 4·joints + 3·num_tracks doubles (each rotation's w x y z, then the
  // translations); addFrame moves the frames there a block of kMotionBlock at a time once `spill` is
  // set, spillFrames all of them. Read back a block at a time (a const motion is read by one thread).
  std::shared_ptr<RowSpill> spill;
  int spilled_frames = 0;
  static constexpr int kMotionBlock = 1024;

  int jointCount() const { return static_cast<int>(joints.size()); }
  /// Index of the joint named exactly `name`, -1 when absent.
  int jointIndex(const std::string& name) const;
  /// The reference stays valid until a frame of another block (kMotionBlock frames) is read.
  const Eigen::Quaterniond& rotation(int frame, int joint) const {
    if (frame < spilled_frames) return spilledBlock(frame).rotations[blockIndex(frame, joints.size(), joint)];
    return rotations[static_cast<size_t>(frame - spilled_frames) * joints.size() + static_cast<size_t>(joint)];
  }
  /// Of a frame in memory (frame ≥ spilled_frames: the reader's).
  Eigen::Quaterniond& rotation(int frame, int joint) {
    assert(frame >= spilled_frames);
    return rotations[static_cast<size_t>(frame - spilled_frames) * joints.size() + static_cast<size_t>(joint)];
  }
  /// The joint's translation from its parent at `frame` (the animated one, else the rest offset).
  Vec3 localTranslation(int frame, int joint) const {
    const int t = joints[static_cast<size_t>(joint)].track;
    if (t < 0) return joints[static_cast<size_t>(joint)].offset;
    if (frame < spilled_frames)
      return spilledBlock(frame).translations[blockIndex(frame, static_cast<size_t>(num_tracks), t)];
    return translations[static_cast<size_t>(frame - spilled_frames) * static_cast<size_t>(num_tracks) +
                        static_cast<size_t>(t)];
  }
  Vec3 rootTranslation(int frame) const { return localTranslation(frame, 0); }
  /// Animated translation `track` of a frame in memory (frame ≥ spilled_frames: the reader's).
  Vec3& translation(int frame, int track) {
    assert(frame >= spilled_frames);
    return translations[static_cast<size_t>(frame - spilled_frames) * static_cast<size_t>(num_tracks) +
                        static_cast<size_t>(track)];
  }
  /// Appends one frame (identity rotations, rest translations) and returns its index; with `spill`,
  /// first moves a full block of the frames in memory there.
  int addFrame();
  /// Moves every frame in memory to `spill` (set). Throws what the spill throws.
  void spillFrames();
  /// Keeps frames [first, first + count) only (of a motion not spilled: std::logic_error otherwise).
  void keepFrames(int first, int count);
  /// The frames released (the skeleton stays; num_frames too).
  void releaseFrames();
  /// Whether the frames held (in memory and spilled) are num_frames × joints and × num_tracks.
  bool framesConsistent() const;

 private:
  struct Block {
    int first = -1;
    std::vector<Eigen::Quaterniond> rotations;
    std::vector<Vec3> translations;
  };
  mutable Block block_;
  const Block& spilledBlock(int frame) const;
  static size_t blockIndex(int frame, size_t per_frame, int k) {
    return static_cast<size_t>(frame % kMotionBlock) * per_frame + static_cast<size_t>(k);
  }
};

/// Checks the invariants (parents before children, one root, end sites are leaves, sizes consistent,
/// unit quaternions, finite numbers). Throws MocapError naming `motion.source` and the fault.
void validateSkeletonMotion(const SkeletonMotion& motion);

/// R = R_a0(θ0) · R_a1(θ1) · R_a2(θ2) (axes 0 = x, 1 = y, 2 = z, all different; angles in radians):
/// the rotation of Euler channels applied in the order they are written (BVH convention).
Eigen::Quaterniond eulerToQuaternion(const std::array<int, 3>& axes, const Vec3& angles);
/// The inverse: angles (radians) with R = R_a0 R_a1 R_a2; θ1 in [-π/2, π/2], θ0 and θ2 in (-π, π].
/// At gimbal lock (|θ1| = π/2) θ2 is set to 0.
Vec3 rotationToEuler(const Mat3& R, const std::array<int, 3>& axes);

}  // namespace mrac
