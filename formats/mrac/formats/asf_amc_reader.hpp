// Acclaim ASF (skeleton) + AMC (motion) → SkeletonMotion, as written by Vicon BodyBuilder for the CMU
// database.
//
// ASF: `:units` (length: file lengths are inches / length, so CMU's 0.45 gives 0.0254 / 0.45 =
// 0.056444 m per unit; angle deg | rad), `:root` (order of the AMC root values, axis order of the
// pre-set orientation, position, orientation), `:bonedata` (per bone: direction in the rest pose's
// global axes, length, axis = the bone frame's orientation as Euler angles with their order, dof =
// the bone's AMC values in order), `:hierarchy` (parent → children). '#' starts a comment; commas and
// parentheses are white space (limits are read and ignored).
//
// Rotation conventions (Acclaim, CMU mocapPlayer): a list of rotation tokens (axis order "XYZ",
// dof "rx ry rz", root order "RX RY RZ") is applied about fixed axes in the order written, so
// "XYZ" is R = Rz Ry Rx. A bone's motion in the rest pose's global axes is L = C M Cᵀ (C: its axis,
// M: its AMC rotation); the root's is O M (O: the pre-set orientation). Each bone becomes a joint at
// the bone's start, offset from its parent's start by the parent's length × direction; a leaf bone
// also gets an end-site joint "<bone>_end" at its tip; the root joint is "root" at position + the AMC
// root translation.
//
// AMC: optional ":FULLY-SPECIFIED", ":DEGREES" / ":RADIANS" (else the ASF angle unit), then frames:
// a frame number line (consecutive) and one line per bone with dofs. AMC has no frame rate: the
// rate is an option (CMU captured at 120 Hz). Errors are MocapError "file:line: what was expected".
#pragma once

#include <array>
#include <iosfwd>
#include <string>
#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

/// One AMC value of a bone or of the root: a rotation or a translation about/along x, y or z.
struct AsfDof {
  bool rotation = true;
  int axis = 0;  // 0 = x, 1 = y, 2 = z
};

struct AsfBone {
  std::string name;
  int id = 0;
  int parent = -1;  // bone index; -1 = the root
  Vec3 direction = Vec3::UnitX();  // unit, rest-pose global axes
  double length = 0.0;  // file units
  Vec3 axis = Vec3::Zero();  // radians
  std::array<int, 3> axis_order{0, 1, 2};  // as written ("XYZ" = {0, 1, 2}: R = Rz Ry Rx)
  std::vector<AsfDof> dofs;  // AMC value order (rotations only)
  long line = 0;  // where the bone's block begins
};

/// The ASF description, in file units (angles in radians).
struct AsfSkeleton {
  std::string source;
  std::string name;
  double length = 1.0;  // :units length (file lengths are inches / length)
  double mass = 1.0;
  bool degrees = true;  // :units angle
  double metres_per_unit = 0.0254;  // 0.0254 / length
  std::vector<AsfDof> root_order;  // AMC root values in order (TX TY TZ RX RY RZ)
  std::array<int, 3> root_axis_order{0, 1, 2};
  Vec3 root_position = Vec3::Zero();  // file units
  Vec3 root_orientation = Vec3::Zero();  // radians
  std::vector<AsfBone> bones;  // file order
  std::vector<int> dfs;  // bone indices depth first from the root (hierarchy order)

  int boneIndex(const std::string& name) const;  // -1 when absent
};

struct AsfAmcReadOptions {
  double rate = 120.0;  // AMC has no frame rate (CMU: 120 Hz)
  double metres_per_unit = 0.0;  // > 0 overrides the ASF :units length
  int skip_frames = 0;  // frames dropped at the start
  long max_frames = 10'000'000;  // a longer AMC is refused
  long long max_motion_bytes = 1LL << 30;  // frames × (joints + 1) × 32 bytes: a longer AMC is refused
                                           // when it reaches this (1 GiB), never an out-of-memory kill
  std::shared_ptr<RowSpill> spill;  // set: the frames go there as they are read (SkeletonMotion::spill)
};

AsfSkeleton readAsf(std::istream& in, const std::string& source);
AsfSkeleton readAsfString(const std::string& text, const std::string& source);
AsfSkeleton readAsfFile(const std::string& path);

/// Reads AMC motion for `skeleton`.
SkeletonMotion readAmc(const AsfSkeleton& skeleton, std::istream& in, const std::string& source,
                       const AsfAmcReadOptions& options = {});
SkeletonMotion readAmcString(const AsfSkeleton& skeleton, const std::string& text, const std::string& source,
                             const AsfAmcReadOptions& options = {});
SkeletonMotion readAsfAmcFiles(const std::string& asf_path, const std::string& amc_path,
                               const AsfAmcReadOptions& options = {});

/// The SkeletonMotion joint tree of an ASF skeleton (no frames), metres: what readAmc fills.
SkeletonMotion asfSkeletonMotion(const AsfSkeleton& skeleton, const AsfAmcReadOptions& options = {});

}  // namespace mrac::formats
