#include "mrac/zmp.hpp"

#include "mrac/rnea.hpp"

namespace mrac {

ZmpResult zmpOfWrench(const Vec6& f_net, double min_normal_force, double ground_z) {
  ZmpResult r;
  r.f_net = f_net;
  const double fz = f_net(5);
  if (!(fz > min_normal_force)) return r;
  r.supported = true;
  const double h = ground_z;
  r.p = Vec3((-f_net(1) + h * f_net(3)) / fz, (f_net(0) + h * f_net(4)) / fz, h);
  return r;
}

ZmpResult computedZmp(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                      const Eigen::Ref<const VecX>& a, double min_normal_force, double ground_z) {
  rnea(model, data, q, v, a);
  const Vec6 f_t = data.tau.head<6>();
  return zmpOfWrench(data.Xup[0].applyTransposeForce(f_t), min_normal_force, ground_z);
}

ZmpResult computedZmpAtKinematics(const Model& model, Data& data, const Eigen::Ref<const VecX>& v,
                                  const Eigen::Ref<const VecX>& a, double min_normal_force, double ground_z) {
  rneaAtKinematics(model, data, v, a);
  const Vec6 f_t = data.tau.head<6>();
  return zmpOfWrench(data.Xup[0].applyTransposeForce(f_t), min_normal_force, ground_z);
}

}  // namespace mrac
