#include "mrac/rnea.hpp"

#include "mrac/kinematics.hpp"

namespace mrac {

namespace {

const VecX& rneaImpl(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                     const Eigen::Ref<const VecX>& a, const std::vector<Vec6>* fext) {
  forwardKinematics(model, data, q);
  Vec6 a_grav;
  a_grav.head<3>().setZero();
  a_grav.tail<3>() = -model.gravity;

  // Forward pass.
  data.v[0] = v.head<6>();
  data.a[0] = data.Xup[0].apply(a_grav) + a.head<6>();
  {
    const Vec6 Iv = model.inertia[0] * data.v[0];
    data.f[0] = model.inertia[0] * data.a[0] + crossForce(data.v[0], Iv);
  }
  for (int i = 1; i < model.nb; ++i) {
    const int k = model.joint_type[i] == JointType::Prismatic ? 5 : 2;
    const double qd = v(model.idx_v[i]);
    const int p = model.parent[i];
    const Transform& X = data.Xup[i];
    Vec6& vi = data.v[i];
    vi = X.apply(data.v[p]);
    vi(k) += qd;
    Vec6& ai = data.a[i];
    ai = X.apply(data.a[p]);
    // v_i × (S q̇) with S = e_k
    if (k == 2) {
      ai(0) += vi(1) * qd;
      ai(1) -= vi(0) * qd;
      ai(3) += vi(4) * qd;
      ai(4) -= vi(3) * qd;
    } else {
      ai(3) += vi(1) * qd;
      ai(4) -= vi(0) * qd;
    }
    ai(k) += a(model.idx_v[i]);
    const Inertia& I = model.inertia[i];
    const Vec6 Iv = I * vi;
    data.f[i] = I * ai + crossForce(vi, Iv);
  }
  if (fext) {
    for (int i = 0; i < model.nb; ++i) {
      const Vec6& fw = (*fext)[i];
      if (fw.isZero(0.0)) continue;
      data.f[i] -= Transform::fromPose(data.oMi[i]).applyForce(fw);
    }
  }
  // Backward pass.
  for (int i = model.nb - 1; i >= 1; --i) {
    const int k = model.joint_type[i] == JointType::Prismatic ? 5 : 2;
    data.tau(model.idx_v[i]) = data.f[i](k);
    data.f[model.parent[i]] += data.Xup[i].applyTransposeForce(data.f[i]);
  }
  data.tau.head<6>() = data.f[0];
  return data.tau;
}

}  // namespace

const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a) {
  return rneaImpl(model, data, q, v, a, nullptr);
}

const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a, const std::vector<Vec6>& fext_world) {
  if (static_cast<int>(fext_world.size()) != model.nb)
    throw std::invalid_argument("rnea: fext has " + std::to_string(fext_world.size()) + " entries, expected " +
                                std::to_string(model.nb) + " (one per body)");
  return rneaImpl(model, data, q, v, a, &fext_world);
}

const VecX& nonLinearEffects(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                             const Eigen::Ref<const VecX>& v) {
  return rneaImpl(model, data, q, v, data.zero_nv, nullptr);
}

}  // namespace mrac
