#include "mrac/crba.hpp"

#include "mrac/kinematics.hpp"

namespace mrac {

Mat6 inertiaToParent(const Transform& X, const Mat6& I) {
  const Mat6 Xm = X.matrix();
  return Xm.transpose() * I * Xm;
}

const MatX& crba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  forwardKinematics(model, data, q);
  for (int i = 0; i < model.nb; ++i) data.Ic[i] = model.inertia_matrix[i];
  for (int i = model.nb - 1; i >= 1; --i) data.Ic[model.parent[i]] += inertiaToParent(data.Xup[i], data.Ic[i]);

  MatX& M = data.M;
  for (int i = model.nb - 1; i >= 1; --i) {
    const int k = model.joint_type[i] == JointType::Prismatic ? 5 : 2;
    const int vi = model.idx_v[i];
    Vec6 F = data.Ic[i].col(k);
    M(vi, vi) = F(k);
    int j = i;
    while (model.parent[j] > 0) {
      F = data.Xup[j].applyTransposeForce(F);
      j = model.parent[j];
      const int kj = model.joint_type[j] == JointType::Prismatic ? 5 : 2;
      M(vi, model.idx_v[j]) = M(model.idx_v[j], vi) = F(kj);
    }
    F = data.Xup[j].applyTransposeForce(F);  // into the base frame
    M.block<6, 1>(0, vi) = F;
    M.block<1, 6>(vi, 0) = F.transpose();
  }
  M.topLeftCorner<6, 6>() = data.Ic[0];
  // Entries between bodies on different branches are never written: zero since Data was built.
  return M;
}

}  // namespace mrac
