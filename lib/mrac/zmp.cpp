#include "mrac/zmp.hpp"

#include "mrac/rnea.hpp"

namespace mrac {

ZmpResult zmpOfWrench(const Vec6& f_net, double min_normal_force) {
  ZmpResult r;
  r.f_net = f_net;
  const double fz = f_net(5);
  if (!(fz > min_normal_force)) return r;
  r.supported = true;
  r.p = Vec3(-f_net(1) / fz, f_net(0) / fz, 0.0);
  return r;
}

ZmpResult computedZmp(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                      const Eigen::Ref<const VecX>& a, double min_normal_force) {
  rnea(model, data, q, v, a);
  const Vec6 f_t = data.tau.head<6>();
  return zmpOfWrench(data.Xup[0].applyTransposeForce(f_t), min_normal_force);
}

}  // namespace mrac
