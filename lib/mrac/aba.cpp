#include "mrac/aba.hpp"

#include <Eigen/Cholesky>

#include "mrac/argument_checks.hpp"
#include "mrac/crba.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

namespace {

inline int axisOf(const Model& model, int i) { return model.joint_type[i] == JointType::Prismatic ? 5 : 2; }

const VecX& abaImpl(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                    const Eigen::Ref<const VecX>& tau, const std::vector<Vec6>* fext) {
  detail::checkSize("aba", "tau", tau.size(), model.nv);
  forwardKinematics(model, data, q, v);
  for (int i = 0; i < model.nb; ++i) {
    const Vec6& vi = data.v[i];
    data.IA[i] = model.inertia_matrix[i];
    data.pA[i] = crossForce(vi, model.inertia[i] * vi);
    if (i > 0) {
      Vec6 Sqd = Vec6::Zero();
      Sqd(axisOf(model, i)) = v(model.idx_v[i]);
      data.c[i] = crossMotion(vi, Sqd);
    }
    if (fext && !(*fext)[i].isZero(0.0)) data.pA[i] -= Transform::fromPose(data.oMi[i]).applyForce((*fext)[i]);
  }
  for (int i = model.nb - 1; i >= 1; --i) {
    const int k = axisOf(model, i);
    data.U[i] = data.IA[i].col(k);
    data.D[i] = data.U[i](k);
    data.u[i] = tau(model.idx_v[i]) - data.pA[i](k);
    const Mat6 Ia = data.IA[i] - data.U[i] * data.U[i].transpose() / data.D[i];
    const Vec6 pa = data.pA[i] + Ia * data.c[i] + data.U[i] * (data.u[i] / data.D[i]);
    const int p = model.parent[i];
    data.IA[p] += inertiaToParent(data.Xup[i], Ia);
    data.pA[p] += data.Xup[i].applyTransposeForce(pa);
  }
  Vec6 a_grav;
  a_grav.head<3>().setZero();
  a_grav.tail<3>() = -model.gravity;
  data.a[0] = data.IA[0].llt().solve(Vec6(tau.head<6>() - data.pA[0]));
  data.qdd.head<6>() = data.a[0] - data.Xup[0].apply(a_grav);
  for (int i = 1; i < model.nb; ++i) {
    const int k = axisOf(model, i);
    data.a[i] = data.Xup[i].apply(data.a[model.parent[i]]) + data.c[i];
    const double qdd = (data.u[i] - data.U[i].dot(data.a[i])) / data.D[i];
    data.qdd(model.idx_v[i]) = qdd;
    data.a[i](k) += qdd;
  }
  return data.qdd;
}

}  // namespace

const VecX& aba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                const Eigen::Ref<const VecX>& tau) {
  return abaImpl(model, data, q, v, tau, nullptr);
}

const VecX& aba(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                const Eigen::Ref<const VecX>& tau, const std::vector<Vec6>& fext_world) {
  if (static_cast<int>(fext_world.size()) != model.nb)
    throw std::invalid_argument("aba: fext has " + std::to_string(fext_world.size()) + " entries, expected " +
                                std::to_string(model.nb) + " (one per body)");
  return abaImpl(model, data, q, v, tau, &fext_world);
}

const Mat6& baseArticulatedInertia(const Model& model, Data& data, const Eigen::Ref<const VecX>& q) {
  forwardKinematics(model, data, q);
  for (int i = 0; i < model.nb; ++i) data.IA[i] = model.inertia_matrix[i];
  for (int i = model.nb - 1; i >= 1; --i) {
    const int k = axisOf(model, i);
    const Vec6 U = data.IA[i].col(k);
    const Mat6 Ia = data.IA[i] - U * U.transpose() / U(k);
    data.IA[model.parent[i]] += inertiaToParent(data.Xup[i], Ia);
  }
  return data.IA[0];
}

}  // namespace mrac
