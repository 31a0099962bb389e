#include "mrac/mocap/skeleton_kinematics.hpp"

namespace mrac {

void skeletonForwardKinematics(const SkeletonMotion& m, int frame, std::vector<Pose>& X_W) {
  const size_t n = m.joints.size();
  if (X_W.size() != n) X_W.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const SkeletonJoint& J = m.joints[j];
    const Mat3 R = m.rotation(frame, static_cast<int>(j)).toRotationMatrix();
    const Vec3 t = m.localTranslation(frame, static_cast<int>(j));
    if (J.parent < 0) {
      X_W[j].R = R;
      X_W[j].p = t;
    } else {
      const Pose& P = X_W[static_cast<size_t>(J.parent)];
      X_W[j].p = P.p + P.R * t;
      X_W[j].R = P.R * R;
    }
  }
}

void skeletonRestPose(const SkeletonMotion& m, std::vector<Pose>& X_W) {
  const size_t n = m.joints.size();
  if (X_W.size() != n) X_W.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const SkeletonJoint& J = m.joints[j];
    X_W[j].R.setIdentity();
    X_W[j].p = J.parent < 0 ? J.offset : Vec3(X_W[static_cast<size_t>(J.parent)].p + J.offset);
  }
}

}  // namespace mrac
