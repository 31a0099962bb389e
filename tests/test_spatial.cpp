// Spatial algebra: every written-out product against the 6x6 matrices of docs/notation.md.
#include <random>

#include "mrac/spatial.hpp"
#include "test_util.hpp"

using namespace mrac;
using mrac::test::kTightRel;

namespace {
Transform randomTransform(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return Transform(Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix(),
                   Vec3(u(rng), u(rng), u(rng)));
}
}  // namespace

TEST(Spatial, TransformProductsMatchMatrices) {
  std::mt19937 rng(1);
  for (int k = 0; k < 100; ++k) {
    const Transform X = randomTransform(rng), Y = randomTransform(rng);
    const Vec6 v = test::randomVector(6, rng), f = test::randomVector(6, rng);
    const Mat6 Xm = X.matrix();
    EXPECT_LT(test::relErr(X.apply(v), Vec6(Xm * v)), kTightRel);
    EXPECT_LT(test::relErr(X.applyForce(f), Vec6(Xm.inverse().transpose() * f)), kTightRel);
    EXPECT_LT(test::relErr(X.applyInverse(v), Vec6(Xm.inverse() * v)), kTightRel);
    EXPECT_LT(test::relErr(X.applyTransposeForce(f), Vec6(Xm.transpose() * f)), kTightRel);
    EXPECT_LT(test::relErr((X * Y).matrix(), Mat6(Xm * Y.matrix())), kTightRel);
    EXPECT_LT(test::relErr(X.inverse().matrix(), Mat6(Xm.inverse())), kTightRel);
    // Pose round trip and method.md's iXj = [R 0; R S(p)ᵀ R].
    EXPECT_LT(test::relErr(Transform::fromPose(X.toPose()).matrix(), Xm), kTightRel);
    Mat6 ref = Mat6::Zero();
    ref.topLeftCorner<3, 3>() = X.E;
    ref.bottomRightCorner<3, 3>() = X.E;
    ref.bottomLeftCorner<3, 3>() = X.E * skew(X.r).transpose();
    EXPECT_LT(test::relErr(Xm, ref), kTightRel);
  }
}

TEST(Spatial, CrossProductsAndInertia) {
  std::mt19937 rng(2);
  for (int k = 0; k < 100; ++k) {
    const Vec6 v = test::randomVector(6, rng), m = test::randomVector(6, rng);
    Mat6 crm = Mat6::Zero();
    crm.topLeftCorner<3, 3>() = skew(v.head<3>());
    crm.bottomRightCorner<3, 3>() = skew(v.head<3>());
    crm.bottomLeftCorner<3, 3>() = skew(v.tail<3>());
    EXPECT_LT(test::relErr(crossMotion(v, m), Vec6(crm * m)), kTightRel);
    EXPECT_LT(test::relErr(crossForce(v, m), Vec6(-crm.transpose() * m)), kTightRel);
    const Inertia I = Inertia::fromMassComInertia(2.0, test::randomVector(3, rng), Vec3(0.3, 0.4, 0.5).asDiagonal());
    EXPECT_LT(test::relErr(I * v, Vec6(I.matrix() * v)), kTightRel);
    // Inertia expressed in another frame equals Xᵀ I X.
    const Transform X = randomTransform(rng);  // body X parent
    const Inertia Ip = I.expressedIn(X.toPose());
    EXPECT_LT(test::relErr(Ip.matrix(), Mat6(X.matrix().transpose() * I.matrix() * X.matrix())), kTightRel);
    EXPECT_NEAR(Ip.inertiaAboutCom().trace(), I.inertiaAboutCom().trace(), 1e-12);
  }
}

// log3 against Eigen's AngleAxisd (quaternion route) over the whole range: random rotations, angles
// near 0 (down to 1e-12 rad) and near π (within 1e-9 of it), and slightly non-orthonormal matrices as
// products of many rotations leave them.
TEST(Spatial, Log3AgainstEigenAngleAxis) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto axis = [&] { return Vec3(u(rng), u(rng), u(rng)).normalized(); };
  auto eigenLog = [](const Mat3& R) {
    const Eigen::AngleAxisd aa(R);
    return Vec3(aa.angle() * aa.axis());
  };
  std::vector<double> angles = {0.0, 1e-12, 1e-8, 1e-5, 1e-4, 2e-4,        0.01,        0.5,        1.0,
                                2.0, 2.6,   2.7,  3.0,  3.1,  M_PI - 1e-4, M_PI - 1e-6, M_PI - 1e-9};
  for (int k = 0; k < 200; ++k) angles.push_back(M_PI * 0.5 * (1.0 + u(rng)));
  for (double th : angles) {
    const Vec3 a = axis();
    const Mat3 R = Eigen::AngleAxisd(th, a).toRotationMatrix();
    const Vec3 w = log3(R), we = eigenLog(R);
    EXPECT_LT((w - we).norm(), 1e-12 * std::max(1.0, th) + (th > M_PI - 1e-4 ? 1e-7 : 0.0)) << "angle " << th;
    EXPECT_LT(test::relErr(exp3(w), R), 1e-12) << "angle " << th;
    EXPECT_NEAR(w.norm(), th, 1e-12) << "angle " << th;
  }
  EXPECT_EQ(log3(Mat3::Identity()), Vec3::Zero());
  // A product of 1,000 rotations: not orthonormal to the last bit, still the same log.
  Mat3 R = Mat3::Identity();
  for (int k = 0; k < 1000; ++k) R = R * Eigen::AngleAxisd(0.3 * u(rng), axis()).toRotationMatrix();
  EXPECT_LT((log3(R) - eigenLog(R)).norm(), 1e-10);
}

TEST(Spatial, ExpLog) {
  std::mt19937 rng(3);
  for (int k = 0; k < 100; ++k) {
    const Vec6 t = test::randomVector(6, rng, 1.0);  // |ω| < π: log is unique
    const Pose X = exp6(t);
    EXPECT_LT(test::relErr(log6(X), t), 1e-9);
    EXPECT_LT(test::relErr(exp3(log3(X.R)), X.R), 1e-12);
  }
  // Small twists: exp ≈ I + twist.
  Vec6 t = Vec6::Zero();
  t << 1e-9, 0, 0, 0, 2e-9, 0;
  EXPECT_NEAR(exp6(t).p.y(), 2e-9, 1e-20);
  // URDF rpy: fixed axes x then y then z.
  const Mat3 R = rpyToRot(Vec3(0.1, 0.2, 0.3));
  const Mat3 ref = (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.2, Vec3::UnitY()) *
                    Eigen::AngleAxisd(0.1, Vec3::UnitX()))
                       .toRotationMatrix();
  EXPECT_LT(test::relErr(R, ref), 1e-15);
}
