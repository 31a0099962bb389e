// Any supported mocap clip → SkeletonMotion, by extension: .bvh (BVH), .amc (CMU AMC with its ASF:
// the --asf file, else the only .asf in the folder, else <subject>.asf / <subject>-*.asf), .c3d (C3D
// markers → joint centres, marker_skeleton.hpp), .npz (AMASS / SMPL-family pose parameters through the
// user's body model, smpl_reader.hpp).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct SmplModel;

struct ClipReadOptions {
  std::string asf;  // the ASF of an AMC clip (empty: found beside it)
  double metres_per_unit = 0.0;  // > 0 overrides the file's (or guessed) unit
  int skip_frames = 0;  // frames dropped at the start (a T-pose)
  double amc_rate = 120.0;  // AMC files carry no rate
  std::string body_model;  // the SMPL-family model .npz of .npz motions (--body-model)
  std::shared_ptr<const SmplModel> body_model_loaded;  // that model read once (else read per clip)
  /// Set: the frames go to a spill as they are read (BVH, AMC) or once read (C3D, SMPL), not in
  /// memory (issue 18: SkeletonMotion::spill; formats::fileRowSpills).
  std::function<std::shared_ptr<RowSpill>()> frame_spill;
};

/// An input format readClip takes (mrac formats lists them; docs/mocap.md describes them).
struct ClipFormat {
  const char* extension;  // lower case, with the dot; matched ignoring case
  const char* name;
  const char* needs;  // what the file must hold, and what else reading it takes
  const char* naming;  // the joint names it gives: naming tables of retargeting (retarget.hpp)
};
/// .bvh, .amc, .c3d, .npz.
const std::vector<ClipFormat>& clipFormats();

/// True for the extensions readClip takes (clipFormats).
bool isClipFile(const std::string& path);
/// Throws MocapError (bad content, names file and line) or std::runtime_error (unknown kind, no ASF).
SkeletonMotion readClip(const std::string& path, const ClipReadOptions& options = {});
/// The ASF an AMC clip uses (throws when none or several fit).
std::string asfFor(const std::string& amc_path);

}  // namespace mrac::formats
