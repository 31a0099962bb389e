// AMASS / SMPL-family motions (.npz) → SkeletonMotion, through the user's own body model file
// (docs/mocap.md "AMASS and SMPL-family .npz": where to get one, why mrac ships none).
//
// Body model (SMPL, SMPL-H or SMPL-X .npz, as the model websites distribute them): `v_template`
// (V × 3), `shapedirs` (V × 3 × S), `J_regressor` (J × V, dense), `kintree_table` (2 × J: row 0 the
// parents, the root's any value outside 0..J-1). The first 22 joints must form the SMPL body tree
// (pelvis, left_hip, right_hip, spine1, left_knee, ..., left_wrist, right_wrist); J = 24 (SMPL: then
// the hands), 52 (SMPL-H: 15 finger joints per hand), 55 (SMPL-X: jaw, eyes, fingers) or any J ≥ 22
// (joint<k> beyond 21). Read once, reduced to its joints (the vertices are not kept):
//   J_template = J_regressor · v_template                 (J × 3)
//   J_shapedirs = J_regressor · shapedirs                  (J × 3 × S)
// (at most 1000 joints and J × V × S ≤ 1e9, 4× SMPL-X's), so that the rest joints of shape β (B ≤ S
// values) are exactly J_regressor · (v_template + shapedirs · β):
//   J_rest(β) = J_template + J_shapedirs · β
//
// Motion (AMASS): `trans` (N × 3, metres), `betas` (B or 1 × B), `mocap_framerate` (SMPL-H) or
// `mocap_frame_rate` (SMPL-X), the axis-angle pose either as `poses` (N × 3K, K ≥ 22, joint order of
// the family) or as the SMPL-X split `root_orient` (N × 3) + `pose_body` (N × 63) [+ `pose_jaw`
// (N × 3), `pose_eye` (N × 6), `pose_hand` (N × 90)]; `gender` is kept. The body joints 0..21 come
// from root_orient + pose_body when present, else from poses; joints 22.. from poses when K = J
// (the model's own layout), else from pose_jaw / pose_eye / pose_hand for an SMPL-X (55) or SMPL-H
// (52, hands only) model, else they stay at rest (they do not move the landmarks).
//
// Skeleton: joint j at offset J_rest,j − J_rest,parent(j) from its parent, rotated by its axis-angle
// vector (Rodrigues); the root translated by trans(f) + J_rest,0 (SMPL's global translation applies
// after the pose, about the rest pelvis):
//   X_W,0 = [ R_0 | trans + J_rest,0 ],   X_W,j = X_W,parent(j) · [ R_j | J_rest,j − J_rest,parent(j) ]
// which is SMPL's joint placement G_j (its linear blend skinning of the vertices is not needed).
// Axes: AMASS is Z up (its root orientation turns the Y-up model upright), so units.up = Z; a Y-up
// SMPL motion is found by retargeting's upright test (retarget.hpp). Joint names: those of the
// smplx package (pelvis, left_hip, ..., right_wrist; retargeting's "smpl" naming table).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "mrac/formats/npz_reader.hpp"
#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

/// An SMPL-family body model reduced to its joints (immutable once read; shared by every clip of a batch).
struct SmplModel {
  std::string source;
  std::string family;  // "SMPL", "SMPL-H", "SMPL-X" or "SMPL-family"
  int num_vertices = 0, num_shapes = 0;  // V, S
  std::vector<int> parents;  // J, -1 for the root
  std::vector<std::string> names;  // J
  Eigen::MatrixXd joint_template;  // J × 3
  Eigen::MatrixXd joint_shapedirs;  // 3J × S: row 3j + c, column s
  int jointCount() const { return static_cast<int>(parents.size()); }
};

/// The names of the first 22 joints (the body) and their parents, as every SMPL-family model has them.
const std::vector<std::string>& smplBodyJointNames();
const std::vector<int>& smplBodyParents();

SmplModel readSmplModel(const NpzArchive& archive);
/// Throws MocapError naming the file and the missing key or the bad shape.
SmplModel readSmplModelFile(const std::string& path);
/// J_rest(β), J × 3. Throws MocapError when β has more values than the model's S.
Eigen::MatrixXd smplRestJoints(const SmplModel& model, const Eigen::VectorXd& betas);

/// An AMASS / SMPL-family motion, the pose laid out for one model.
struct SmplMotion {
  std::string source;
  double rate = 0.0;  // frames per second
  std::string gender;  // as written ("male", "female", "neutral"), empty when absent
  std::string layout;  // "poses" or "root_orient+pose_body" (and "+poses", "+pose_hand", ... for joints 22..)
  Eigen::VectorXd betas;
  int num_frames = 0;
  int posed_joints = 22;  // joints whose rotation the file gives (the others stay at rest)
  Eigen::MatrixXd trans;  // N × 3
  Eigen::MatrixXd pose;  // N × 3J: the axis-angle vector of every model joint (zero for those at rest)
};

/// Throws MocapError naming the file and the missing key or the bad shape (and, for a body model
/// given as the motion, what it is).
SmplMotion readSmplMotion(const NpzArchive& archive, const SmplModel& model);

/// The SkeletonMotion of a motion through a model (header comment); `metres_per_unit` > 0 rescales.
SkeletonMotion smplSkeleton(const SmplModel& model, const SmplMotion& motion, double metres_per_unit = 0.0);

/// readSmplMotion + smplSkeleton of the file `path`.
SkeletonMotion readSmplMotionFile(const std::string& path, const SmplModel& model, double metres_per_unit = 0.0);

}  // namespace mrac::formats
