// Forward kinematics of a mocap skeleton (skeleton_motion.hpp).
//
//   X_W,root(f) = [ R_root(f) | t_root(f) ]
//   X_W,j(f)    = X_W,parent(j)(f) · [ R_j(f) | t_j(f) ]     (t_j = the rest offset or the animated translation)
//
// i.e. p_W,j = p_W,parent + R_W,parent t_j and R_W,j = R_W,parent R_j: the BVH convention. Coordinates
// are the skeleton's own (source axes, metres). Reads one frame; writes one pose per joint into X_W
// (resized once to the joint count, then reused without allocation).
#pragma once

#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac {

/// Global placement of every joint at `frame`.
void skeletonForwardKinematics(const SkeletonMotion& motion, int frame, std::vector<Pose>& X_W);

/// Global placement of every joint in the rest pose (identity rotations, rest offsets, the root at
/// its rest offset).
void skeletonRestPose(const SkeletonMotion& motion, std::vector<Pose>& X_W);

}  // namespace mrac
