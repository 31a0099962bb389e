// SkeletonMotion, Euler conversions and skeleton forward kinematics on skeletons built in code.
#include <cmath>
#include <random>

#include "mrac/mocap/skeleton_kinematics.hpp"
#include "mrac/mocap/skeleton_motion.hpp"
#include "test_util.hpp"

namespace mrac {
namespace {

constexpr double kRotTol = 1e-12;  // rotation comparisons after a few trigonometric round trips

Mat3 axisRot(int axis, double a) { return Eigen::AngleAxisd(a, Vec3::Unit(axis)).toRotationMatrix(); }

TEST(Euler, AllSixOrdersMatchTheMatrixProductAndInvert) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.1, 3.1), mid(-1.5, 1.5);
  const std::array<std::array<int, 3>, 6> orders{{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  for (const auto& o : orders) {
    for (int trial = 0; trial < 200; ++trial) {
      const Vec3 e(u(rng), mid(rng), u(rng));
      const Mat3 R = axisRot(o[0], e(0)) * axisRot(o[1], e(1)) * axisRot(o[2], e(2));
      EXPECT_LT((eulerToQuaternion(o, e).toRotationMatrix() - R).norm(), kRotTol);
      const Vec3 back = rotationToEuler(R, o);
      EXPECT_LT((back - e).norm(), 1e-9) << "order " << o[0] << o[1] << o[2];
    }
    // Gimbal lock: the decomposition still reproduces the rotation.
    const Mat3 G = axisRot(o[0], 0.4) * axisRot(o[1], M_PI / 2) * axisRot(o[2], -0.3);
    const Vec3 g = rotationToEuler(G, o);
    EXPECT_LT((eulerToQuaternion(o, g).toRotationMatrix() - G).norm(), 1e-9);
  }
}

/// A three-joint chain with an end site, root translated, built by hand.
SkeletonMotion chain() {
  SkeletonMotion m;
  m.source = "chain (in code)";
  m.rate = 100;
  m.joints.resize(4);
  m.joints[0] = {"root", -1, Vec3(0, 0, 0), false, 0, {}};
  m.joints[1] = {"a", 0, Vec3(0, 1, 0), false, -1, {}};
  m.joints[2] = {"b", 1, Vec3(2, 0, 0), false, -1, {}};
  m.joints[3] = {"b_end", 2, Vec3(0, 0, 3), true, -1, {}};
  m.num_tracks = 1;
  m.addFrame();
  m.addFrame();
  return m;
}

TEST(SkeletonKinematics, HandComputedChain) {
  SkeletonMotion m = chain();
  // Frame 1: root at (1, 2, 3) turned 90° about z; joint a turned 90° about x.
  m.translations[1] = Vec3(1, 2, 3);
  m.rotation(1, 0) = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  m.rotation(1, 1) = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
  validateSkeletonMotion(m);
  std::vector<Pose> X;
  skeletonForwardKinematics(m, 0, X);
  EXPECT_LT((X[3].p - Vec3(2, 1, 3)).norm(), kRotTol);
  skeletonForwardKinematics(m, 1, X);
  // a: root + Rz·(0,1,0) = (1,2,3) + (-1,0,0) = (0,2,3)
  EXPECT_LT((X[1].p - Vec3(0, 2, 3)).norm(), kRotTol);
  // b: a + Rz Rx·(2,0,0) = (0,2,3) + Rz(2,0,0) = (0,4,3)
  EXPECT_LT((X[2].p - Vec3(0, 4, 3)).norm(), kRotTol);
  // b_end: b + Rz Rx·(0,0,3): Rx(0,0,3) = (0,-3,0), Rz(0,-3,0) = (3,0,0) → (3,4,3)
  EXPECT_LT((X[3].p - Vec3(3, 4, 3)).norm(), kRotTol);
  std::vector<Pose> rest;
  skeletonRestPose(m, rest);
  EXPECT_LT((rest[3].p - Vec3(2, 1, 3)).norm(), kRotTol);
}

TEST(SkeletonMotion, KeepFramesAndValidation) {
  SkeletonMotion m = chain();
  m.addFrame();
  m.translations[2] = Vec3(5, 5, 5);
  m.keepFrames(2, 1);
  EXPECT_EQ(m.num_frames, 1);
  EXPECT_EQ(m.rootTranslation(0), Vec3(5, 5, 5));
  validateSkeletonMotion(m);
  EXPECT_THROW(m.keepFrames(0, 2), MocapError);

  SkeletonMotion bad = chain();
  bad.joints[3].parent = 3;
  EXPECT_THROW(validateSkeletonMotion(bad), MocapError);
  bad = chain();
  bad.rotations[1].coeffs() *= 2.0;
  EXPECT_THROW(validateSkeletonMotion(bad), MocapError);
  bad = chain();
  bad.joints[2].end_site = true;  // an end site with a child
  EXPECT_THROW(validateSkeletonMotion(bad), MocapError);
}

TEST(MocapError, MessageNamesFileAndLine) {
  const MocapError e("clip.bvh", 12, "expected 3 values");
  EXPECT_STREQ(e.what(), "clip.bvh:12: expected 3 values");
  EXPECT_EQ(e.file(), "clip.bvh");
  EXPECT_EQ(e.line(), 12);
  EXPECT_STREQ(MocapError("clip.bvh", 0, "x").what(), "clip.bvh: x");
}

}  // namespace
}  // namespace mrac
