#include "mrac/centroidal.hpp"

#include "mrac/com.hpp"
#include "mrac/crba.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

namespace {
// A body-coordinate force as [n; f] about the CoM in world-aligned coordinates.
Vec6 toCentroidal(const Pose& X_WB, const Vec3& com, const Vec6& f_B) {
  Vec6 out;
  const Vec3 f = X_WB.R * f_B.tail<3>();
  out.head<3>() = X_WB.R * f_B.head<3>() + (X_WB.p - com).cross(f);
  out.tail<3>() = f;
  return out;
}
}  // namespace

const Vec6& centroidalMomentum(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                               const Eigen::Ref<const VecX>& v) {
  centerOfMass(model, data, q);
  forwardKinematics(model, data, q, v);
  data.hg.setZero();
  for (int i = 0; i < model.nb; ++i) data.hg += toCentroidal(data.oMi[i], data.com, model.inertia[i] * data.v[i]);
  return data.hg;
}

const Mat6X& centroidalMomentumMatrix(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  centerOfMass(model, data, q);
  for (int i = 0; i < model.nb; ++i) data.Ic[i] = model.inertia_matrix[i];
  for (int i = model.nb - 1; i >= 1; --i) data.Ic[model.parent[i]] += inertiaToParent(data.Xup[i], data.Ic[i]);
  for (int i = 1; i < model.nb; ++i) {
    const int k = model.joint_type[i] == JointType::Prismatic ? 5 : 2;
    data.Ag.col(model.idx_v[i]) = toCentroidal(data.oMi[i], data.com, data.Ic[i].col(k));
  }
  for (int k = 0; k < 6; ++k) data.Ag.col(k) = toCentroidal(data.oMi[0], data.com, data.Ic[0].col(k));
  return data.Ag;
}

}  // namespace mrac
