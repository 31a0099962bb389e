#include "mrac/kinematics.hpp"

#include <cmath>

#include "mrac/argument_checks.hpp"
#include "mrac/configuration.hpp"

namespace mrac {

Data::Data(const Model& model)
    : Xup(model.nb), oMi(model.nb), v(model.nb, Vec6::Zero()), a(model.nb, Vec6::Zero()), oMf(model.frames.size()),
      f(model.nb, Vec6::Zero()), tau(VecX::Zero(model.nv)), M(MatX::Zero(model.nv, model.nv)), Ic(model.nb),
      IA(model.nb), pA(model.nb), c(model.nb), U(model.nb), D(model.nb), u(model.nb), qdd(VecX::Zero(model.nv)),
      J(Mat6X::Zero(6, model.nv)), Jcom(Mat3X::Zero(3, model.nv)), subtree_mass(model.nb), subtree_mc(model.nb),
      Ag(Mat6X::Zero(6, model.nv)), zero_nv(VecX::Zero(model.nv)) {}

static void positions(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  detail::checkData("forwardKinematics", model, data);
  detail::checkSize("forwardKinematics", "q", q.size(), model.nq);
  const Pose X_WB = basePose(q);
  data.oMi[0] = X_WB;
  data.Xup[0] = Transform::fromPose(X_WB);
  for (int i = 1; i < model.nb; ++i) {
    jointTransform(model, i, q(model.idx_q[i]), data.Xup[i]);
    const Pose& P = data.oMi[model.parent[i]];
    const Transform& X = data.Xup[i];
    data.oMi[i].R.noalias() = P.R * X.E.transpose();
    data.oMi[i].p.noalias() = P.R * X.r;
    data.oMi[i].p += P.p;
  }
}

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) { positions(model, data, q); }

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                       const Eigen::Ref<const VecX>& v) {
  detail::checkSize("forwardKinematics", "v", v.size(), model.nv);
  positions(model, data, q);
  data.v[0] = v.head<6>();
  for (int i = 1; i < model.nb; ++i) {
    data.v[i] = data.Xup[i].apply(data.v[model.parent[i]]);
    data.v[i](model.joint_type[i] == JointType::Prismatic ? 5 : 2) += v(model.idx_v[i]);
  }
}

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                       const Eigen::Ref<const VecX>& a) {
  detail::checkSize("forwardKinematics", "v", v.size(), model.nv);
  detail::checkSize("forwardKinematics", "a", a.size(), model.nv);
  positions(model, data, q);
  data.v[0] = v.head<6>();
  data.a[0] = a.head<6>();
  for (int i = 1; i < model.nb; ++i) {
    const int k = model.joint_type[i] == JointType::Prismatic ? 5 : 2;
    const double qd = v(model.idx_v[i]);
    Vec6& vi = data.v[i];
    vi = data.Xup[i].apply(data.v[model.parent[i]]);
    vi(k) += qd;
    Vec6 Sqd = Vec6::Zero();
    Sqd(k) = qd;
    data.a[i] = data.Xup[i].apply(data.a[model.parent[i]]) + crossMotion(vi, Sqd);
    data.a[i](k) += a(model.idx_v[i]);
  }
}

void updateFramePlacements(const Model& model, Data& data) {
  for (size_t k = 0; k < model.frames.size(); ++k) data.oMf[k] = framePlacement(model, data, static_cast<int>(k));
}

}  // namespace mrac
