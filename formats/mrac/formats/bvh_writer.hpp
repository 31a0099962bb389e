// SkeletonMotion → BVH text.
//
// The hierarchy is written depth-first with children in joint-index order; each joint keeps its
// source channel layout when it has one (a joint with an animated translation always gets its
// position channels; a rotation its layout cannot hold gets the missing rotation axes appended),
// otherwise: "Xposition Yposition Zposition Zrotation Xrotation Yrotation" for a translated joint,
// "Zrotation Xrotation Yrotation" for the others; end-site joints become End Site blocks. Numbers are
// written in the shortest form that reads back to the same double, so BVH → SkeletonMotion → BVH →
// SkeletonMotion keeps names, parents, offsets, translations and the rate bit for bit (in metres) and
// rotations to rounding (Euler angles are recomputed from the quaternions; docs/mocap.md).
#pragma once

#include <iosfwd>
#include <string>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct BvhWriteOptions {
  double metres_per_unit = 0.0;  // length unit of the written file; 0 = the motion's source unit
};

void writeBvh(const SkeletonMotion& motion, std::ostream& out, const BvhWriteOptions& options = {});
std::string writeBvhString(const SkeletonMotion& motion, const BvhWriteOptions& options = {});
/// Throws MocapError when the file cannot be written.
void writeBvhFile(const SkeletonMotion& motion, const std::string& path, const BvhWriteOptions& options = {});

}  // namespace mrac::formats
