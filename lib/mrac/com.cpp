#include "mrac/com.hpp"

#include "mrac/kinematics.hpp"

namespace mrac {

const Vec3& centerOfMass(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  forwardKinematics(model, data, q);
  for (int i = 0; i < model.nb; ++i) {
    const Inertia& I = model.inertia[i];
    data.subtree_mass[i] = I.m;
    data.subtree_mc[i] = data.oMi[i].R * I.h + I.m * data.oMi[i].p;
  }
  for (int i = model.nb - 1; i >= 1; --i) {
    data.subtree_mass[model.parent[i]] += data.subtree_mass[i];
    data.subtree_mc[model.parent[i]] += data.subtree_mc[i];
  }
  data.com = data.subtree_mc[0] / data.subtree_mass[0];
  return data.com;
}

const Mat3X& comJacobian(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  centerOfMass(model, data, q);
  const double M = data.subtree_mass[0];
  for (int i = 1; i < model.nb; ++i) {
    const Pose& X = data.oMi[i];
    const Vec3 axis = X.R.col(2);
    const int c = model.idx_v[i];
    if (model.joint_type[i] == JointType::Prismatic)
      data.Jcom.col(c) = axis * (data.subtree_mass[i] / M);
    else
      data.Jcom.col(c) = axis.cross(data.subtree_mc[i] - data.subtree_mass[i] * X.p) / M;
  }
  const Pose& B = data.oMi[0];
  data.Jcom.block<3, 3>(0, 0) = -skew(data.com - B.p) * B.R;
  data.Jcom.block<3, 3>(0, 3) = B.R;
  return data.Jcom;
}

}  // namespace mrac
