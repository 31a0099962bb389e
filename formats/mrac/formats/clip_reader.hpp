// Any supported mocap clip → SkeletonMotion, by extension: .bvh (BVH), .amc (CMU AMC with its ASF:
// the --asf file, else the only .asf in the folder, else <subject>.asf / <subject>-*.asf), .c3d (C3D
// markers → joint centres, marker_skeleton.hpp).
#pragma once

#include <string>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct ClipReadOptions {
  std::string asf;  // the ASF of an AMC clip (empty: found beside it)
  double metres_per_unit = 0.0;  // > 0 overrides the file's (or guessed) unit
  int skip_frames = 0;  // frames dropped at the start (a T-pose)
  double amc_rate = 120.0;  // AMC files carry no rate
};

/// True for the extensions readClip takes.
bool isClipFile(const std::string& path);
/// Throws MocapError (bad content, names file and line) or std::runtime_error (unknown kind, no ASF).
SkeletonMotion readClip(const std::string& path, const ClipReadOptions& options = {});
/// The ASF an AMC clip uses (throws when none or several fit).
std::string asfFor(const std::string& amc_path);

}  // namespace mrac::formats
