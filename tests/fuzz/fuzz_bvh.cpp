// libFuzzer harness: BVH text → readBvhString (docs/robustness.md). A MocapError is the expected
// answer to bad input; anything else (another exception, a sanitizer report, a motion that breaks
// the SkeletonMotion invariants or non-finite forward kinematics of a bounded skeleton) is a finding.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "mrac/formats/bvh_reader.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mrac::SkeletonMotion m;
  mrac::formats::BvhReadOptions o;
  o.skip_frames = size > 0 ? data[0] % 3 : 0;  // exercise skipping too
  try {
    m = mrac::formats::readBvhString(text, "fuzz.bvh", o);
  } catch (const mrac::MocapError&) {
    return 0;
  }
  mrac::validateSkeletonMotion(m);  // throws (an uncaught exception: a finding) when the reader lied
  std::vector<mrac::Pose> X;
  for (int f : {0, m.num_frames - 1}) {
    if (f < 0 || f >= m.num_frames) continue;  // no frame kept (skip_frames = all of them): nothing to pose
    mrac::skeletonForwardKinematics(m, f, X);
    for (const mrac::Pose& p : X)
      if (!p.R.allFinite()) std::abort();  // rotations are unit quaternions: always finite
  }
  return 0;
}
