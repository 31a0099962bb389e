// Labelled C3D markers (a Vicon plug-in-gait-like set, as CMU records) → joint centres → a
// SkeletonMotion whose joints are named after the retargeting landmarks ("pelvis", "chest", "head",
// "r_shoulder", ... "l_ankle", and "r_toe", "l_toe"), so retargeting (lib/mrac/mocap/retarget.hpp,
// naming "c3d-markers") and IK take it like any skeleton. docs/mocap.md has the marker table.
//
// Every joint carries its own translation track (like the Bandai-Namco BVH files), so forward
// kinematics puts each joint exactly at its centre, with the segment orientations below (pelvis,
// thorax, head, hands; hips, knees, ankles and toes take the pelvis', shoulders and elbows the
// thorax'). The rest offsets are the local translations of the first complete frame.
// Frames where a marker the centres need is missing (after the reader's gap filling) repeat the
// nearest complete frame (`held_frames` counts them); a clip with no complete frame, or without one of
// the required markers, is refused with a MocapError naming the markers.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrac/formats/c3d_reader.hpp"
#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct MarkerSkeletonOptions {
  std::vector<std::pair<std::string, std::string>> markers;  // role ("LASI", "LKNE", ...) → label, over the table
  double marker_diameter = 0.014;  // m (SEG:MARKER_DIAMETER of the file, mm, when present)
  double knee_width = 0.10, ankle_width = 0.07, elbow_width = 0.07;  // m, joint widths (medial offsets)
  double shoulder_offset = 0.05;  // m: shoulder centre below the acromion marker (thorax axis)
};

struct MarkerSkeletonInfo {
  std::vector<std::pair<std::string, std::string>> used;  // role → the file's label
  int held_frames = 0;  // frames copied from the nearest complete frame
};

/// The joint-centre skeleton of labelled markers. Throws MocapError (source = the C3D file).
SkeletonMotion markerSkeleton(const C3dMarkers& markers, const MarkerSkeletonOptions& options = {},
                              MarkerSkeletonInfo* info = nullptr);

}  // namespace mrac::formats
