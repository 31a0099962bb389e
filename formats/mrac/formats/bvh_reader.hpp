// BVH (Biovision hierarchy) → SkeletonMotion.
//
// Any hierarchy and joint naming; per joint 0..6 channels in any order (Xposition..Zrotation,
// case-insensitive); rotations applied in the order written (R = R_c1 R_c2 R_c3, degrees); a position
// channel gives that component of the joint's translation from its parent and replaces the OFFSET
// component (the Bandai-Namco files animate every joint this way; for a root at OFFSET 0 0 0 it is the
// usual root position); "End Site" blocks become end-site joints named "<parent>_end". Streaming:
// the file is read line by line and every frame line is converted at once into the compact per-frame
// arrays (one unit quaternion per joint, one vector per translated joint), so memory stays near the
// size of those arrays (about 1.2× the text for the CMU clips).
//
// Lengths are converted once to metres: by `metres_per_unit` when given, otherwise by a guess from
// the skeleton's size (the longest joint-to-joint path of a human is ≈ 2.2 m: the candidate among m,
// cm, mm, inch and CMU units (1/0.45 inch) closest to that, in log scale). Axes are not changed; the
// up axis the caller states is recorded. Errors are MocapError "file:line: what was expected".
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct BvhReadOptions {
  double metres_per_unit = 0.0;  // > 0: the file's length unit in metres; 0: guess (recorded in units)
  UpAxis up = UpAxis::Y;  // the file's vertical axis (recorded, the data are not rotated)
  int skip_frames = 0;  // frames dropped at the start (1 drops the T-pose of the cgspeed clips)
  bool snap_rate = true;  // rate 1/Frame Time rounded to an integer when within 1e-4 relative of one
  long max_frames = 10'000'000;  // a larger declared frame count is refused before allocating
  long long max_motion_bytes = 1LL << 30;  // frames × (joints + translated joints) × 32 bytes: more is refused
                                           // before allocating (1 GiB: an hour at 120 Hz of 270 joints)
  std::shared_ptr<RowSpill> spill;  // set: the frames go there as they are read (SkeletonMotion::spill)
};

/// Reads a BVH stream. `source` names it in messages; `size_hint` (bytes left in the stream, -1 when
/// unknown) lets the reader refuse a frame count the data cannot hold before allocating for it.
SkeletonMotion readBvh(std::istream& in, const std::string& source, const BvhReadOptions& options = {},
                       long long size_hint = -1);
/// Reads BVH text held in memory.
SkeletonMotion readBvhString(const std::string& text, const std::string& source, const BvhReadOptions& options = {});
/// Reads a BVH file. Throws MocapError (also when it cannot be opened).
SkeletonMotion readBvhFile(const std::string& path, const BvhReadOptions& options = {});

/// The length unit guess: metres per unit for joints whose offsets are in raw file units, and its name.
double guessMetresPerUnit(const std::vector<SkeletonJoint>& joints, std::string* name = nullptr);

}  // namespace mrac::formats
