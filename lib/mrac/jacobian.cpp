#include "mrac/jacobian.hpp"

#include <stdexcept>
#include <string>

#include "mrac/argument_checks.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

void frameJacobian(const Model& model, const Data& data, int frame, Eigen::Ref<Mat6X> J) {
  if (frame < 0 || frame >= static_cast<int>(model.frames.size()))
    throw std::invalid_argument("frameJacobian: frame " + std::to_string(frame) +
                                " is not a frame of the model, expected 0 to " +
                                std::to_string(model.frames.size() - 1));
  detail::checkSize("frameJacobian", "J (columns)", J.cols(), model.nv);
  detail::checkData("frameJacobian", model, data);
  J.setZero();
  const Frame& fr = model.frames[frame];
  const Vec3 p = (data.oMi[fr.body] * fr.placement).p;
  for (int i = fr.body; i > 0; i = model.parent[i]) {
    const Pose& X = data.oMi[i];
    const Vec3 axis = X.R.col(2);
    const int c = model.idx_v[i];
    if (model.joint_type[i] == JointType::Prismatic) {
      J.block<3, 1>(3, c) = axis;
    } else {
      J.block<3, 1>(0, c) = axis;
      J.block<3, 1>(3, c) = axis.cross(p - X.p);
    }
  }
  const Pose& B = data.oMi[0];
  J.block<3, 3>(0, 0) = B.R;
  J.block<3, 3>(3, 0) = -skew(p - B.p) * B.R;
  J.block<3, 3>(3, 3) = B.R;
}

const Mat6X& frameJacobian(const Model& model, Data& data, int frame) {
  frameJacobian(model, data, frame, data.J);
  return data.J;
}

Vec6 frameVelocity(const Model& model, const Data& data, int frame) {
  const Frame& fr = model.frames[frame];
  const Vec6& v = data.v[fr.body];
  const Vec3 w = v.head<3>();
  const Vec3 pv = v.tail<3>() + w.cross(fr.placement.p);  // frame-origin velocity, body coordinates
  const Mat3& R = data.oMi[fr.body].R;
  Vec6 out;
  out.head<3>() = R * w;
  out.tail<3>() = R * pv;
  return out;
}

Vec6 frameClassicalAcceleration(const Model& model, const Data& data, int frame) {
  const Frame& fr = model.frames[frame];
  const Vec6& v = data.v[fr.body];
  const Vec6& a = data.a[fr.body];
  const Vec3 w = v.head<3>(), p = fr.placement.p;
  const Vec3 pv = v.tail<3>() + w.cross(p);
  // classical acceleration of a body point: a_lin + ω̇ × p + ω × (v + ω × p)
  const Vec3 pa = a.tail<3>() + a.head<3>().cross(p) + w.cross(pv);
  const Mat3& R = data.oMi[fr.body].R;
  Vec6 out;
  out.head<3>() = R * a.head<3>();
  out.tail<3>() = R * pa;
  return out;
}

Vec6 frameJdotQdot(const Model& model, Data& data, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                   int frame) {
  forwardKinematics(model, data, q, v, data.zero_nv);
  return frameClassicalAcceleration(model, data, frame);
}

}  // namespace mrac
