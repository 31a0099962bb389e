// The reusable workspace of the algorithms: sized once from a Model, then reused for every call
// (no allocation per call). One Data per thread; a Model is shared read-only.
#pragma once

#include <vector>

#include "mrac/model.hpp"

namespace mrac {

struct Data {
  explicit Data(const Model& model);

  // Kinematics (forward_kinematics): per body.
  std::vector<Transform> Xup;  // λ(i)Xi at the current q: motion from the parent body to body i
  std::vector<Pose> oMi;  // X_WB: body placement in the world
  std::vector<Vec6> v;  // body spatial velocity, body coordinates
  std::vector<Vec6> a;  // body spatial acceleration, body coordinates (rnea: gravity offset included)
  std::vector<Pose> oMf;  // frame placements (updateFramePlacements)

  // Inverse dynamics (rnea).
  std::vector<Vec6> f;  // force transmitted by each body's joint, body coordinates
  VecX tau;  // generalised forces, nv; tau.head<6>() = f_t, the base (fictitious joint) force

  // Mass matrix (crba) and composite inertias.
  MatX M;  // nv x nv
  std::vector<Mat6> Ic;  // composite rigid-body inertia of each subtree, body coordinates

  // Forward dynamics (aba).
  std::vector<Mat6> IA;  // articulated-body inertia, body coordinates
  std::vector<Vec6> pA;  // articulated bias force
  std::vector<Vec6> c;  // velocity-product acceleration
  std::vector<Vec6> U;
  std::vector<double> D, u;
  VecX qdd;  // nv

  // Jacobians, centre of mass, centroidal momentum.
  Mat6X J;  // 6 x nv frame Jacobian, [angular; linear], world-aligned at the frame origin
  Vec3 com = Vec3::Zero();  // p_WCoM
  Mat3X Jcom;  // 3 x nv
  std::vector<double> subtree_mass;
  std::vector<Vec3> subtree_mc;  // Σ m c over the subtree, world coordinates
  Vec6 hg = Vec6::Zero();  // centroidal momentum [k_G; l] about the CoM, world-aligned
  Mat6X Ag;  // 6 x nv centroidal momentum matrix

  VecX zero_nv;  // a zero vector of size nv (scratch)
};

}  // namespace mrac
