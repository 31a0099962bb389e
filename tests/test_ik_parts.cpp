// The IK's building blocks, each checked an independent way: capsule distance against brute-force
// sampling, the QP against its KKT conditions, the smoothing kernel's identities, leg IK exactness,
// double-support rates against finite differences, the torso height clamp, collision gradients
// against finite differences.
#include <Eigen/QR>
#include <cmath>
#include <random>

#include "mrac/configuration.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/capsule_distance.hpp"
#include "mrac/ik/collision_constraint.hpp"
#include "mrac/ik/double_support.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/leg_ik.hpp"
#include "mrac/ik/qp_active_set.hpp"
#include "mrac/ik/torso_reference.hpp"
#include "mrac/ik/trajectory_smoothing.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "test_util.hpp"

using namespace mrac;
using namespace mrac::ik;

namespace {
constexpr double kExactPose = 1e-9;  // m and rad: leg IK on reachable poses
constexpr double kRateTol = 1e-9;  // soles' velocity / acceleration with the exact rates
constexpr double kFdTol = 1e-5;  // central differences, step 1e-6

const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}
}  // namespace

// --- Landmark pre-filter ---------------------------------------------------------------------------

// The in-place pre-filter (a ring of the ⌈3σ·rate⌉ + 1 input frames it reaches back to, issue 18) gives
// the whole-clip Gaussian's numbers bit for bit: against the formula evaluated here on an untouched
// copy of the clip, for a window shorter than the clip, one longer than it (the ring holds the whole
// clip), and landmarks missing in some frames.
TEST(LandmarkSmoothing, InPlaceRingEqualsTheWholeClipGaussianBitForBit) {
  std::mt19937 rng(18);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const auto& [n, sigma] : {std::pair<int, double>{400, 0.04}, {40, 0.5}, {2, 0.04}, {7, 0.04}}) {
    LandmarkMotion in;
    in.rate = 120;
    in.frames.resize(static_cast<size_t>(n));
    Vec3 w = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      LandmarkFrame& f = in.frames[static_cast<size_t>(i)];
      w += 0.05 * Vec3(g(rng), g(rng), g(rng));
      for (int l = 0; l < kLandmarkCount; ++l) {
        f.valid[l] = l != 3 && !(l == 5 && i % 11 == 4);  // one landmark never there, one missing at times
        f.p[l] = Vec3(l + 0.01 * g(rng), 0.3 * std::sin(i / 17.0) + 0.01 * g(rng), 0.9 + 0.01 * g(rng));
        f.R[l] = exp3(w + 0.02 * Vec3(g(rng), g(rng), g(rng)));
      }
    }
    // The Gaussian over the whole clip, every input frame read from the untouched copy.
    LandmarkMotion want = in;
    const double sf = sigma * in.rate;
    const int half = static_cast<int>(std::ceil(3 * sf));
    for (int i = 0; i < n; ++i)
      for (int l = 0; l < kLandmarkCount; ++l) {
        const LandmarkFrame& a = in.frames[static_cast<size_t>(i)];
        if (!a.valid[l]) continue;
        Vec3 p = Vec3::Zero(), r = Vec3::Zero();
        double W = 0;
        for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j) {
          const LandmarkFrame& b = in.frames[static_cast<size_t>(j)];
          if (!b.valid[l]) continue;
          const double wj = std::exp(-0.5 * (j - i) * (j - i) / (sf * sf));
          p += wj * b.p[l];
          r += wj * log3(a.R[l].transpose() * b.R[l]);
          W += wj;
        }
        want.frames[static_cast<size_t>(i)].p[l] = p / W;
        want.frames[static_cast<size_t>(i)].R[l] = a.R[l] * exp3(r / W);
      }
    LandmarkMotion got = in;
    smoothLandmarksInPlace(got, sigma);
    const LandmarkMotion copied = smoothLandmarks(in, sigma);
    int differing = 0, moved = 0;
    for (int i = 0; i < n; ++i)
      for (int l = 0; l < kLandmarkCount; ++l) {
        const LandmarkFrame &a = want.frames[static_cast<size_t>(i)], &b = got.frames[static_cast<size_t>(i)],
                            &c = copied.frames[static_cast<size_t>(i)];
        differing += (a.p[l] != b.p[l] || a.R[l] != b.R[l] || b.p[l] != c.p[l] || b.R[l] != c.R[l]) ? 1 : 0;
        moved += n > 2 && a.valid[l] && a.p[l] != in.frames[static_cast<size_t>(i)].p[l] ? 1 : 0;
      }
    EXPECT_EQ(differing, 0) << n << " frames, sigma " << sigma;
    if (n > 2) EXPECT_GT(moved, 0) << "the filter must change the landmarks for this test to mean anything";
  }
}

// --- Capsule distance ------------------------------------------------------------------------------

TEST(CapsuleDistance, MatchesBruteForceSampling) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  constexpr int kGrid = 301;
  for (int c = 0; c < 300; ++c) {
    Vec3 p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng)), q0(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
    if (c % 5 == 1) q1 = q0 + 0.7 * (p1 - p0);  // parallel
    if (c % 5 == 2) p1 = p0;  // a point
    if (c % 5 == 3) q0 = p0 + 0.3 * (p1 - p0), q1 = q0 + Vec3(u(rng), u(rng), u(rng));  // touching
    const SegmentClosest sc = closestPointsSegments(p0, p1, q0, q1);
    double best = 1e9;
    for (int i = 0; i < kGrid; ++i)
      for (int k = 0; k < kGrid; ++k) {
        const double s = i / (kGrid - 1.0), t = k / (kGrid - 1.0);
        best = std::min(best, ((p0 + s * (p1 - p0)) - (q0 + t * (q1 - q0))).norm());
      }
    const double grid_err = 0.5 / (kGrid - 1.0) * ((p1 - p0).norm() + (q1 - q0).norm());
    EXPECT_LE(sc.distance, best + 1e-12) << "case " << c;
    EXPECT_GE(sc.distance, best - grid_err) << "case " << c;
    EXPECT_NEAR((sc.cp - sc.cq).norm(), sc.distance, 1e-12);
    EXPECT_TRUE(sc.s >= 0 && sc.s <= 1 && sc.t >= 0 && sc.t <= 1);
    const CapsuleDistance cd = capsuleDistance(p0, p1, 0.1, q0, q1, 0.05);
    EXPECT_NEAR(cd.clearance, sc.distance - 0.15, 1e-12);
    EXPECT_NEAR(cd.normal.norm(), 1.0, 1e-12);
  }
}

TEST(CapsuleDistance, KnownCases) {
  // Crossing segments 0.3 apart in z.
  SegmentClosest a = closestPointsSegments(Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0.3), Vec3(0, 1, 0.3));
  EXPECT_NEAR(a.distance, 0.3, 1e-15);
  EXPECT_NEAR(a.s, 0.5, 1e-15);
  // Parallel, overlapping: distance 0.2 wherever.
  a = closestPointsSegments(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 0.2, 0), Vec3(2, 0.2, 0));
  EXPECT_NEAR(a.distance, 0.2, 1e-15);
  // Collinear, apart: end to end.
  a = closestPointsSegments(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1.5, 0, 0), Vec3(3, 0, 0));
  EXPECT_NEAR(a.distance, 0.5, 1e-15);
  // Two points.
  a = closestPointsSegments(Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(0, 3, 4), Vec3(0, 3, 4));
  EXPECT_NEAR(a.distance, 5.0, 1e-15);
  // Intersecting axes: clearance −(r_a + r_b), a unit normal all the same.
  const CapsuleDistance c = capsuleDistance(Vec3(-1, 0, 0), Vec3(1, 0, 0), 0.1, Vec3(0, -1, 0), Vec3(0, 1, 0), 0.1);
  EXPECT_NEAR(c.clearance, -0.2, 1e-15);
  EXPECT_NEAR(c.normal.norm(), 1.0, 1e-15);
}

// --- QP ----------------------------------------------------------------------------------------------

namespace {
// KKT check of x for min ½xᵀHx + gᵀx, lb ≤ x ≤ ub, Cx ≥ d: feasible, multipliers of the active
// constraints (least squares) non-negative, stationarity residual small.
void expectKkt(const MatX& H, const VecX& g, const VecX& lb, const VecX& ub, const MatX& C, const VecX& d,
               const VecX& x) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(d.size());
  constexpr double kFeas = 1e-9, kAct = 1e-8;
  std::vector<VecX> normals;
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(x(i), lb(i) - kFeas);
    EXPECT_LE(x(i), ub(i) + kFeas);
    if (std::abs(x(i) - lb(i)) < kAct) normals.push_back(VecX::Unit(n, i));
    if (std::abs(ub(i) - x(i)) < kAct) normals.push_back(-VecX::Unit(n, i));
  }
  for (int r = 0; r < m; ++r) {
    const double s = C.row(r).dot(x) - d(r);
    EXPECT_GE(s, -kFeas);
    if (std::abs(s) < kAct) normals.push_back(C.row(r).transpose());
  }
  const VecX grad = H * x + g;
  if (normals.empty()) {
    EXPECT_LT(grad.norm(), 1e-9);
    return;
  }
  MatX N(n, normals.size());
  for (size_t k = 0; k < normals.size(); ++k) N.col(k) = normals[k];
  const VecX mu = N.completeOrthogonalDecomposition().solve(grad);
  EXPECT_LT((N * mu - grad).norm(), 1e-8 * std::max(1.0, grad.norm()));
  EXPECT_GE(mu.minCoeff(), -1e-7);
}
}  // namespace

TEST(QpActiveSet, RandomProblemsSatisfyKkt) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int c = 0; c < 300; ++c) {
    const int n = 2 + c % 20, m = c % 7;
    MatX A = MatX::NullaryExpr(n + 3, n, [&]() { return u(rng); });
    const MatX H = A.transpose() * A + 1e-3 * MatX::Identity(n, n);
    const VecX g = VecX::NullaryExpr(n, [&]() { return 3 * u(rng); });
    VecX lb(n), ub(n);
    for (int i = 0; i < n; ++i) {
      lb(i) = -0.5 - 0.5 * std::abs(u(rng));
      ub(i) = 0.5 + 0.5 * std::abs(u(rng));
      if (c % 11 == 0 && i == 0) lb(i) = -std::numeric_limits<double>::infinity();
    }
    MatX C = MatX::NullaryExpr(m, n, [&]() { return u(rng); });
    VecX d = VecX::NullaryExpr(m, [&]() { return -0.3 * std::abs(u(rng)); });  // x = 0 feasible
    BoxInequalityQp qp(n, std::max(1, m));
    VecX x(n);
    ASSERT_EQ(qp.solve(H, g, lb, ub, C, d, m, x), QpStatus::Optimal) << "case " << c;
    expectKkt(H, g, lb, ub, C, d, x);
    // A second solve on the same workspace gives the same answer.
    VecX x2(n);
    qp.solve(H, g, lb, ub, C, d, m, x2);
    EXPECT_LT((x2 - x).norm(), 1e-14);
  }
}

TEST(QpActiveSet, DetectsInfeasibility) {
  const MatX H = MatX::Identity(2, 2);
  const VecX g = VecX::Zero(2), lb = VecX::Constant(2, -1), ub = VecX::Constant(2, 1);
  MatX C(1, 2);
  C << 1, 1;
  VecX d(1);
  d << 3;  // x0 + x1 ≥ 3 with both ≤ 1
  BoxInequalityQp qp(2, 1);
  VecX x(2);
  EXPECT_EQ(qp.solve(H, g, lb, ub, C, d, 1, x), QpStatus::Infeasible);
  MatX Hbad = -MatX::Identity(2, 2);
  EXPECT_EQ(qp.solve(Hbad, g, lb, ub, C, d, 0, x), QpStatus::NotConvex);
  EXPECT_THROW(qp.solve(H, g, lb, ub, C, d, 2, x), std::invalid_argument);
}

// --- Smoothing kernel ----------------------------------------------------------------------------------

TEST(TrajectorySmoothing, KernelIdentities) {
  for (int p = 3; p <= 5; ++p)
    for (int m : {1, 2, 3, 4, 7}) {
      const BsplineKernel k(p, m, 0.005);
      double s0 = 0, s1 = 0, s2 = 0, s1t = 0;
      for (int j = -k.halfWidth(); j <= k.halfWidth(); ++j) {
        EXPECT_GE(k.weight(0, j), 0.0);
        s0 += k.weight(0, j);
        s1 += k.weight(1, j);
        s2 += k.weight(2, j);
        s1t += k.weight(1, j) * (-j * 0.005);  // rate of x(t) = t: Σ w¹_j x_{k−j}
      }
      EXPECT_NEAR(s0, 1.0, 1e-12) << p << " " << m;
      EXPECT_NEAR(s1, 0.0, 1e-9);
      EXPECT_NEAR(s2, 0.0, 1e-6);
      EXPECT_NEAR(s1t, 1.0, 1e-9);
      // Derivative weights are the kernel's derivatives: central differences of K.
      for (double t : {-0.013, -0.004, 0.0021, 0.009}) {
        const double h = 1e-7;
        EXPECT_NEAR(k.kernel(1, t), (k.kernel(0, t + h) - k.kernel(0, t - h)) / (2 * h),
                    1e-4 * std::abs(k.kernel(1, 0.0)) + 1e-3);
        EXPECT_NEAR(k.kernel(2, t), (k.kernel(1, t + h) - k.kernel(1, t - h)) / (2 * h),
                    1e-4 * std::abs(k.kernel(2, 0.0)) + 1e-1);
      }
    }
}

TEST(TrajectorySmoothing, KeepsPositionAndRateBoundsAndStreamsLikeBatch) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const double dt = 0.005, vmax = 2.0;
  std::vector<VecX> x(400, VecX::Zero(2));
  for (size_t k = 1; k < x.size(); ++k)
    for (int i = 0; i < 2; ++i) x[k](i) = std::max(-0.3, std::min(0.3, x[k - 1](i) + vmax * dt * u(rng)));
  const BsplineKernel kernel(3, 4, dt);
  std::vector<VecX> xs, vs, as;
  smoothSamples(kernel, x, xs, vs, as);
  StreamingSmoother st(kernel, 2);
  st.reset(x[0]);
  size_t out = 0;
  for (size_t k = 0; k < x.size() + kernel.halfWidth(); ++k) {
    const bool ready = k < x.size() ? st.push(x[k]) : st.flush();
    if (!ready) continue;
    EXPECT_LT((st.value() - xs[out]).norm(), 1e-13);
    EXPECT_LT((st.rate() - vs[out]).norm(), 1e-10);
    EXPECT_LT((st.acceleration() - as[out]).norm(), 1e-7);
    ++out;
  }
  EXPECT_EQ(out, x.size());
  for (size_t k = 0; k < x.size(); ++k) {
    EXPECT_LE(xs[k].cwiseAbs().maxCoeff(), 0.3 + 1e-12);
    EXPECT_LE(vs[k].cwiseAbs().maxCoeff(), vmax * (1 + 1e-9));
    // The rate is the derivative of the smoothed curve (central differences of the samples).
    if (k > 0 && k + 1 < x.size()) EXPECT_LT((vs[k] - (xs[k + 1] - xs[k - 1]) / (2 * dt)).norm(), 0.05 * vmax);
  }
}

// --- Leg IK --------------------------------------------------------------------------------------------

namespace {
void legIkExactOnReachablePoses(const Robot& robot, int cases) {
  const Model& m = robot.model;
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int side = 0; side < 2; ++side) {
    const LegChain leg = makeLegChain(robot, side);
    int converged = 0;
    double worst_p = 0, worst_r = 0;
    for (int c = 0; c < cases; ++c) {
      LegVector q(leg.dof()), q0(leg.dof());
      gatherLeg(leg, robot.standing_q, q0);
      for (int k = 0; k < leg.dof(); ++k) {
        const double lo = std::max(leg.lower[k] + 0.05, q0(k) - 0.5), hi = std::min(leg.upper[k] - 0.05, q0(k) + 0.5);
        q(k) = 0.5 * (lo + hi) + 0.5 * (hi - lo) * u(rng);
      }
      if (leg.knee_sign * q(leg.knee) < 0.2) q(leg.knee) = leg.knee_sign * 0.2;  // away from the straight knee
      const Pose target = legForward(m, leg, q);
      LegVector sol = q0;
      const LegIkResult r = solveLegIk(m, leg, target, sol);
      const Pose got = legForward(m, leg, sol);
      const double ep = (got.p - target.p).norm(), er = log3(target.R * got.R.transpose()).norm();
      worst_p = std::max(worst_p, ep);
      worst_r = std::max(worst_r, er);
      converged += (r.converged && ep < kExactPose && er < kExactPose) ? 1 : 0;
      for (int k = 0; k < leg.dof(); ++k) {
        EXPECT_GE(sol(k), leg.lower[k]);
        EXPECT_LE(sol(k), leg.upper[k]);
      }
    }
    EXPECT_EQ(converged, cases) << robot.config.name << " side " << side << ": worst " << worst_p << " m, " << worst_r
                                << " rad";
  }
}
}  // namespace

TEST(LegIk, ExactOnReachablePosesAsimo) { legIkExactOnReachablePoses(asimo(), 500); }

TEST(LegIk, ExactOnReachablePosesTalosAndH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  legIkExactOnReachablePoses(formats::loadRobot(MRAC_MODELS_DIR "/talos"), 300);
  legIkExactOnReachablePoses(formats::loadRobot(MRAC_MODELS_DIR "/h1"), 300);  // 5 DoF: reachable poses only
}

TEST(LegIk, JacobianMatchesFiniteDifferences) {
  const Robot& r = asimo();
  const LegChain leg = makeLegChain(r, kLeft);
  LegVector q(leg.dof());
  gatherLeg(leg, r.standing_q, q);
  q(1) += 0.1;
  q(0) -= 0.2;
  LegJacobian J;
  const Pose X = legForward(r.model, leg, q, &J);
  for (int k = 0; k < leg.dof(); ++k) {
    LegVector qp = q, qm = q;
    qp(k) += 1e-6;
    qm(k) -= 1e-6;
    const Pose Xp = legForward(r.model, leg, qp), Xm = legForward(r.model, leg, qm);
    Vec6 fd;
    fd.head<3>() = log3(Xp.R * Xm.R.transpose()) / 2e-6;
    fd.tail<3>() = (Xp.p - Xm.p) / 2e-6;
    EXPECT_LT((fd - J.col(k)).norm(), kFdTol) << k;
  }
  (void)X;
}

// --- Double support ------------------------------------------------------------------------------------

namespace {
// Torso path X(t): p = p0 + t u + t² w / 2, R = R0 exp(t ω) (constant body rate).
struct TorsoPath {
  Pose X0;
  Vec3 u, w, omega;
  Pose at(double t) const { return Pose(X0.R * exp3(t * omega), X0.p + t * u + 0.5 * t * t * w); }
  Vec6 vB(double t) const {
    Vec6 v;
    v.head<3>() = omega;
    v.tail<3>() = at(t).R.transpose() * (u + t * w);
    return v;
  }
  Vec6 aB(double t) const {
    const Mat3 R = at(t).R;
    Vec6 a;
    a.head<3>().setZero();
    a.tail<3>() = R.transpose() * w - omega.cross(R.transpose() * (u + t * w));
    return a;
  }
};

void checkDoubleSupportRates(const Robot& robot, bool exact_torso) {
  const Model& m = robot.model;
  DoubleSupport ds(robot, robot.standing_q);
  Data data(m);
  TorsoPath path{basePose(robot.standing_q), Vec3(0.05, -0.03, -0.04), Vec3(-0.2, 0.3, 0.1), Vec3(0.1, -0.15, 0.2)};
  VecX q = robot.standing_q, v = VecX::Zero(m.nv), a = VecX::Zero(m.nv);
  for (double t : {0.0, 0.2, 0.5}) {
    const DoubleSupportResult r = ds.solve(path.at(t), q);
    ASSERT_TRUE(r.feet_exact) << robot.config.name << " t " << t << " foot err " << r.foot_position_error;
    if (exact_torso) EXPECT_TRUE(r.torso_exact);
    // The base twist actually achieved: for exact torsos the path's; else finite differences of the
    // solved base (a feasible rate, which the projection must reproduce).
    Vec6 vB = path.vB(t);
    if (!exact_torso) {
      VecX qp = q, qm = q;
      ds.solve(path.at(t + 1e-6), qp);
      ds.solve(path.at(t - 1e-6), qm);
      vB = log6(basePose(qm).inverse() * basePose(qp)) / 2e-6;
    }
    ds.velocities(q, vB, v);
    forwardKinematics(m, data, q, v);
    for (int s = 0; s < 2; ++s) EXPECT_LT(frameVelocity(m, data, robot.feet[s].sole_frame).norm(), kRateTol);
    EXPECT_LT((v.head<6>() - vB).norm(), exact_torso ? 1e-12 : 1e-5);
    // Leg rates against central differences of the leg solutions along the path.
    VecX qp = q, qm = q;
    ds.solve(path.at(t + 1e-6), qp);
    ds.solve(path.at(t - 1e-6), qm);
    for (int s = 0; s < 2; ++s)
      for (int j : ds.leg(s).joints) EXPECT_NEAR(v(6 + j), (qp(7 + j) - qm(7 + j)) / 2e-6, 1e-5) << robot.config.name;
    // The leg rate matrix (square legs: one solve with six right-hand sides) column by column against
    // velocities() for each unit base twist, and L v_B against the rates above.
    const int nl = ds.leg(0).dof() + ds.leg(1).dof();
    MatX L(nl, 6);
    ds.legRateMatrix(q, L);
    VecX vc = VecX::Zero(m.nv);
    for (int c = 0; c < 6; ++c) {
      ds.velocities(q, Vec6::Unit(c), vc);
      for (int s = 0, row = 0; s < 2; ++s)
        for (int j : ds.leg(s).joints)
          EXPECT_NEAR(L(row++, c), vc(6 + j), 1e-10) << robot.config.name << " column " << c;
    }
    if (exact_torso) {
      const VecX lv = L * vB;
      for (int s = 0, row = 0; s < 2; ++s)
        for (int j : ds.leg(s).joints) EXPECT_NEAR(lv(row++), v(6 + j), 1e-10) << robot.config.name;
    }
    if (!exact_torso) continue;
    // Accelerations: soles at zero classical acceleration; leg accelerations = d/dt of the rates.
    ds.accelerations(q, v, path.aB(t), a, data);
    forwardKinematics(m, data, q, v, a);
    for (int s = 0; s < 2; ++s)
      EXPECT_LT(frameClassicalAcceleration(m, data, robot.feet[s].sole_frame).norm(), kRateTol);
    VecX vp = VecX::Zero(m.nv), vm = VecX::Zero(m.nv);
    ds.velocities(qp, path.vB(t + 1e-6), vp);
    ds.velocities(qm, path.vB(t - 1e-6), vm);
    for (int s = 0; s < 2; ++s)
      for (int j : ds.leg(s).joints) EXPECT_NEAR(a(6 + j), (vp(6 + j) - vm(6 + j)) / 2e-6, 1e-4);
  }
}
}  // namespace

TEST(DoubleSupport, RatesKeepTheSolesAtRestAsimo) { checkDoubleSupportRates(asimo(), true); }

TEST(DoubleSupport, RatesKeepTheSolesAtRestTalosH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkDoubleSupportRates(formats::loadRobot(MRAC_MODELS_DIR "/talos"), true);
  checkDoubleSupportRates(formats::loadRobot(MRAC_MODELS_DIR "/h1"), false);
}

TEST(DoubleSupport, FiveDofLegsKeepTheFeetExactUnderAnyTorsoTarget) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot h1 = formats::loadRobot(MRAC_MODELS_DIR "/h1");
  DoubleSupport ds(h1, h1.standing_q);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  VecX q = h1.standing_q;
  const Pose X0 = basePose(h1.standing_q);
  for (int c = 0; c < 100; ++c) {
    // Within reach: H1's standing knees (0.5 rad) leave 2.5 cm to full extension.
    const Pose X(X0.R * exp3(Vec3(u(rng), u(rng), u(rng)) * 0.15),
                 X0.p + Vec3(0.04 * u(rng), 0.04 * u(rng), -0.03 + 0.03 * u(rng)));
    const DoubleSupportResult r = ds.solve(X, q);
    EXPECT_TRUE(r.feet_exact) << c << ": " << r.foot_position_error << " m " << r.foot_rotation_error << " rad";
  }
}

// --- Torso height clamp ----------------------------------------------------------------------------------

TEST(TorsoReference, HeightClampKeepsTheKneesBentAndTheLegsInLimits) {
  const Robot& r = asimo();
  DoubleSupport ds(r, r.standing_q);
  TorsoLimits lim;
  TorsoReference torso(ds, lim);
  VecX q = r.standing_q;
  const Pose X0 = basePose(r.standing_q);
  double last_z = -1;
  bool saw_hi = false, saw_lo = false;
  for (double z = X0.p.z() - 0.45; z <= X0.p.z() + 0.35; z += 0.005) {
    const TorsoClampResult c = torso.clamp(Pose(X0.R, Vec3(X0.p.x(), X0.p.y(), z)), q);
    EXPECT_TRUE(c.legs.feet_exact) << z;
    EXPECT_GE(c.slack, -1e-5) << "target height " << z;  // knees ≥ margin, leg joints ≥ margin from limits
    EXPECT_GE(c.X.p.z(), last_z - 1e-9) << "clamped height must not decrease with the target";
    last_z = c.X.p.z();
    saw_hi |= c.height_limited && z > X0.p.z();
    saw_lo |= c.height_limited && z < X0.p.z();
    if (std::abs(z - X0.p.z()) < 0.002) {
      EXPECT_FALSE(c.height_limited);
      EXPECT_NEAR(c.X.p.z(), z, 1e-5);  // standing is not distorted (knee 0.35 rad is 7.5 mm below the reach)
    }
  }
  EXPECT_TRUE(saw_hi);
  EXPECT_TRUE(saw_lo);
  // A jump far beyond reach: knee at the margin (within the softness).
  const TorsoClampResult c = torso.clamp(Pose(X0.R, X0.p + Vec3(0, 0, 0.5)), q);
  for (int s = 0; s < 2; ++s) {
    const LegChain& leg = ds.leg(s);
    EXPECT_NEAR(leg.knee_sign * q(7 + leg.joints[leg.knee]), lim.knee_margin, 1e-3);
  }
  EXPECT_TRUE(c.height_limited);
}

TEST(TorsoReference, SoftLimitsAreSmoothAndBounded) {
  for (double x = -1; x <= 1; x += 0.01) {
    const double y = softClamp(x, -0.3, 0.4, 0.02);
    EXPECT_GE(y, -0.3);
    EXPECT_LE(y, 0.4);
    if (x > -0.3 + 10 * 0.02 && x < 0.4 - 10 * 0.02) EXPECT_NEAR(y, x, 1e-4 * 0.02);
  }
  const Mat3 R = exp3(Vec3(0.2, -0.3, 0.5));
  EXPECT_LT((zyxRotation(zyxAngles(R)) - R).norm(), 1e-14);
}

// --- Collision gradients -----------------------------------------------------------------------------------

TEST(CollisionConstraint, GradientMatchesFiniteDifferences) {
  const Robot& r = asimo();
  const Model& m = r.model;
  // Variables: every joint (the CCLIK uses the upper-body columns for the arms' dampers and the leg
  // columns for the base-twist damper of leg-only pairs).
  std::vector<int> col(m.nb, -1), ub;
  for (int j = 0; j < m.nj; ++j) {
    col[m.bodyOfJoint(j)] = static_cast<int>(ub.size());
    ub.push_back(j);
  }
  Data d(m);
  std::mt19937 rng(8);
  int checked = 0;
  for (int c = 0; c < 40; ++c) {
    VecX q = randomConfiguration(m, rng, 0.5);
    for (int j = 0; j < m.nj; ++j) q(7 + j) = 0.5 * (q(7 + j) + r.standing_q(7 + j));
    forwardKinematics(m, d, q);
    for (int p = 0; p < static_cast<int>(r.capsule_pairs.size()); ++p) {
      Eigen::RowVectorXd G(ub.size());
      const CapsuleDistance cd = capsulePairGradient(r, d, p, col, G);
      if ((cd.cp - cd.cq).norm() < 1e-3) continue;  // axes meet: not differentiable
      for (size_t k = 0; k < ub.size(); ++k) {
        VecX qp = q, qm = q;
        qp(7 + ub[k]) += 1e-6;
        qm(7 + ub[k]) -= 1e-6;
        forwardKinematics(m, d, qp);
        const double dp = capsulePairClearance(r, d, p).clearance;
        forwardKinematics(m, d, qm);
        const double dm = capsulePairClearance(r, d, p).clearance;
        const double fd = (dp - dm) / 2e-6;
        // Parallel axes make the closest points jump; skip kinks (one-sided differences disagree).
        forwardKinematics(m, d, q);
        const double d0 = capsulePairClearance(r, d, p).clearance;
        if (std::abs((dp - d0) - (d0 - dm)) > 1e-9) continue;
        EXPECT_NEAR(G(k), fd, kFdTol) << "pair " << p << " joint " << m.joint_name[ub[k] + 1];
        ++checked;
      }
      forwardKinematics(m, d, q);
    }
  }
  EXPECT_GT(checked, 3000);
}
