#include "mrac/rnea.hpp"

#include "mrac/argument_checks.hpp"
#include "mrac/configuration.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

namespace {

// One body of the forward pass, with the joint axis S = e_K in body coordinates (K = 2 revolute,
// 5 prismatic; a compile-time K keeps the vectors in registers):
//   v_i = X v_λ + S q̇,   a_i = X a_λ + S q̈ + v_i × S q̇,   f_i = I a_i + v_i ×* I v_i
template <int K>
inline void forwardBody(const Transform& X, const Inertia& I, const Vec6& v_p, const Vec6& a_p, double qd, double qdd,
                        Vec6& v_out, Vec6& a_out, Vec6& f_out) {
  Vec6 vi = X.apply(v_p);
  vi(K) += qd;
  Vec6 ai = X.apply(a_p);
  // v_i × (e_K q̇)
  if (K == 2) {
    ai(0) += vi(1) * qd;
    ai(1) -= vi(0) * qd;
    ai(3) += vi(4) * qd;
    ai(4) -= vi(3) * qd;
  } else {
    ai(3) += vi(1) * qd;
    ai(4) -= vi(0) * qd;
  }
  ai(K) += qdd;
  f_out = I * ai + crossForce(vi, I * vi);
  v_out = vi;
  a_out = ai;
}

// q == nullptr: data.Xup (and with fext data.oMi) already hold the transforms (rneaAtKinematics).
const VecX& rneaImpl(const Model& model, Data& data, const Eigen::Ref<const VecX>* q, const Eigen::Ref<const VecX>& v,
                     const Eigen::Ref<const VecX>& a, const std::vector<Vec6>* fext) {
  detail::checkData("rnea", model, data);
  if (q) detail::checkSize("rnea", "q", q->size(), model.nq);
  detail::checkSize("rnea", "v", v.size(), model.nv);
  detail::checkSize("rnea", "a", a.size(), model.nv);
  if (q && fext) {
    forwardKinematics(model, data, *q);  // Xup and the world placements oMi, to bring fext into body coordinates
    q = nullptr;
  }
  // Base: Xup_0 = 0X_W from the base pose (the world is the base's "parent").
  if (q) data.Xup[0] = Transform::fromPose(basePose(*q));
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
    const int p = model.parent[i];
    const double qd = v(model.idx_v[i]), qdd = a(model.idx_v[i]);
    if (q) jointTransform(model, i, (*q)(model.idx_q[i]), data.Xup[i]);
    if (model.joint_type[i] == JointType::Prismatic)
      forwardBody<5>(data.Xup[i], model.inertia[i], data.v[p], data.a[p], qd, qdd, data.v[i], data.a[i], data.f[i]);
    else
      forwardBody<2>(data.Xup[i], model.inertia[i], data.v[p], data.a[p], qd, qdd, data.v[i], data.a[i], data.f[i]);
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

void checkFext(const Model& model, const std::vector<Vec6>& fext_world) {
  if (static_cast<int>(fext_world.size()) != model.nb)
    throw std::invalid_argument("rnea: fext has " + std::to_string(fext_world.size()) + " entries, expected " +
                                std::to_string(model.nb) + " (one per body)");
}

}  // namespace

const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a) {
  return rneaImpl(model, data, &q, v, a, nullptr);
}

const VecX& rnea(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                 const Eigen::Ref<const VecX>& a, const std::vector<Vec6>& fext_world) {
  checkFext(model, fext_world);
  return rneaImpl(model, data, &q, v, a, &fext_world);
}

const VecX& rneaAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                             const Eigen::Ref<const VecX>& a) {
  return rneaImpl(model, data, nullptr, v, a, nullptr);
}

const VecX& rneaAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                             const Eigen::Ref<const VecX>& a, const std::vector<Vec6>& fext_world) {
  checkFext(model, fext_world);
  return rneaImpl(model, data, nullptr, v, a, &fext_world);
}

void addExternalForces(const Model& model, Data& data, const std::vector<Vec6>& fext_world) {
  detail::checkData("addExternalForces", model, data);
  checkFext(model, fext_world);
  for (int b = 0; b < model.nb; ++b) {
    const Vec6& fw = fext_world[b];
    if (fw.isZero(0.0)) continue;
    Vec6 f = -Transform::fromPose(data.oMi[b]).applyForce(fw);  // body b's coordinates
    for (int i = b; i >= 1; i = model.parent[i]) {
      data.tau(model.idx_v[i]) += f(model.joint_type[i] == JointType::Prismatic ? 5 : 2);
      f = data.Xup[i].applyTransposeForce(f);
    }
    data.tau.head<6>() += f;
  }
}

const VecX& nonLinearEffects(const Model& model, Data& data, const Eigen::Ref<const VecX>& q,
                             const Eigen::Ref<const VecX>& v) {
  return rneaImpl(model, data, &q, v, data.zero_nv, nullptr);
}

}  // namespace mrac
