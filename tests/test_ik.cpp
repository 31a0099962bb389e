// End-to-end CCLIK on synthetic landmark motions (the robot's own task frames along a known joint
// motion: reachable exactly), and on unreachable, too fast, self-colliding, crouching and jumping
// targets. Invariants on every output sample: joint limits, velocity limits, soles fixed, capsule
// clearance, smooth q̈ consistent with q̇ and q.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "ik_synthetic.hpp"
#include "mrac/configuration.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/cclik.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "test_util.hpp"

using namespace mrac;
using namespace mrac::ik;

namespace {
constexpr double kFootPosition = 1e-3;  // m: soles fixed to under 1 mm
constexpr double kFootRotation = 0.1 * M_PI / 180;  // rad: and 0.1 degree
constexpr double kReachableMedian = 0.03;  // m: hand error where reachable (median)
constexpr double kSoleRate = 1e-6;  // m/s, m/s²: soles at rest in the output's q̇, q̈

const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

void print(const char* what, const IkSummary& s) {
  std::printf(
      "[ %-28s ] samples %d, not converged %d, hand error median %.2f/%.2f cm p95 %.2f/%.2f cm, "
      "min clearance %.4f m, foot %.2e m %.2e rad, limit violation %.2e, max |v|/vmax %.3f, torso limited %d, "
      "legs unreachable %d, held %d, qp fallback %d\n",
      what, s.samples, s.not_converged, 100 * s.hand_error_median[0], 100 * s.hand_error_median[1],
      100 * s.hand_error_p95[0], 100 * s.hand_error_p95[1], s.min_capsule_distance, s.max_foot_position_error,
      s.max_foot_rotation_error, s.max_limit_violation, s.max_velocity_ratio, s.torso_limited, s.legs_unreachable,
      s.torso_held, s.qp_fallback);
}

// The invariants every output must satisfy, whatever the targets.
void expectInvariants(const Robot& robot, const JointTrajectory& tr, const IkOptions& opt, const IkSummary& s,
                      double clearance_floor) {
  const Model& m = robot.model;
  EXPECT_LE(s.max_limit_violation, 0.0) << "a joint left its URDF position limits";
  EXPECT_LE(s.max_velocity_ratio, 1.0) << "a joint exceeded its URDF velocity limit";
  EXPECT_LT(s.max_foot_position_error, kFootPosition);
  EXPECT_LT(s.max_foot_rotation_error, kFootRotation);
  EXPECT_GE(s.min_capsule_distance, clearance_floor);
  // Soles at rest in q̇ and q̈ (the dynamic filter differentiates nothing: it uses these).
  Data d(m);
  double sole_v = 0, sole_a = 0;
  for (int k = 0; k < tr.size(); k += 3) {
    forwardKinematics(m, d, tr.q[k], tr.v[k], tr.a[k]);
    for (int side = 0; side < 2; ++side) {
      sole_v = std::max(sole_v, frameVelocity(m, d, robot.feet[side].sole_frame).norm());
      sole_a = std::max(sole_a, frameClassicalAcceleration(m, d, robot.feet[side].sole_frame).norm());
    }
    for (int i = 0; i < m.nq; ++i) ASSERT_TRUE(std::isfinite(tr.q[k](i)));
  }
  EXPECT_LT(sole_v, kSoleRate);
  EXPECT_LT(sole_a, kSoleRate);
  std::printf("    soles: max |velocity| %.1e, max |acceleration| %.1e (from q̇, q̈)\n", sole_v, sole_a);
  // q̇ and q̈ are the derivatives of q and q̇ (central differences, O(dt²) agreement).
  const double dt = 1.0 / tr.rate;
  double err_v = 0, err_a = 0, vmax = 0, amax = 0, jmax = 0;
  for (int k = 1; k + 1 < tr.size(); ++k) {
    VecX fdv(m.nv), fda(m.nv);
    fdv.head<6>() = log6(basePose(tr.q[k - 1]).inverse() * basePose(tr.q[k + 1])) / (2 * dt);  // ≈ body twist
    fdv.tail(m.nj) = (tr.q[k + 1].tail(m.nj) - tr.q[k - 1].tail(m.nj)) / (2 * dt);
    fda = (tr.v[k + 1] - tr.v[k - 1]) / (2 * dt);
    err_v = std::max(err_v, (fdv - tr.v[k]).cwiseAbs().maxCoeff());
    err_a = std::max(err_a, (fda - tr.a[k]).cwiseAbs().maxCoeff());
    vmax = std::max(vmax, tr.v[k].cwiseAbs().maxCoeff());
    amax = std::max(amax, tr.a[k].cwiseAbs().maxCoeff());
    jmax = std::max(jmax, ((tr.a[k + 1] - tr.a[k]) / dt).cwiseAbs().maxCoeff());
  }
  std::printf("    consistency: |q̇ − Δq/Δt| ≤ %.2e (max |q̇| %.2f), |q̈ − Δq̇/Δt| ≤ %.2e (max |q̈| %.1f)\n", err_v, vmax,
              err_a, amax);
  // |mean of ẋ over [t − Δt, t + Δt] − ẋ(t)| ≤ Δt max|ẍ|: rigorous bounds, with 50 % slack for
  // the maxima being sampled (and the base's twist-from-log approximation).
  EXPECT_LT(err_v, 1.5 * dt * amax + 1e-6);
  EXPECT_LT(err_a, 1.5 * dt * jmax + 1e-6);
  // Smoothness of the upper body: the raw steps respect ā, and the B-spline kernel (two box
  // factors) keeps |q̈| ≤ ā and |q⃛| ≤ 2ā/h, h its knot spacing — unless the bound gave way to safety.
  int relaxed = 0;
  for (const IkFrameStatus& st : tr.status) relaxed += st.acceleration_relaxed ? 1 : 0;
  std::vector<char> leg(m.nj, 0);
  for (int side = 0; side < 2; ++side)
    for (int j : robot.feet[side].leg_joints) leg[j] = 1;
  const double h = std::max(1L, std::lround(opt.smoothing_width * tr.rate)) * dt;
  double ub_a = 0, ub_j = 0;
  for (int k = 0; k + 1 < tr.size(); ++k)
    for (int j = 0; j < m.nj; ++j) {
      if (leg[j]) continue;
      ub_a = std::max(ub_a, std::abs(tr.a[k](6 + j)));
      ub_j = std::max(ub_j, std::abs(tr.a[k + 1](6 + j) - tr.a[k](6 + j)) / dt);
    }
  std::printf(
      "    upper body: max |q̈| %.1f (bound %.0f), max jerk %.0f (bound %.0f), acceleration bound relaxed in %d steps\n",
      ub_a, opt.max_acceleration, ub_j, 2 * opt.max_acceleration / h, relaxed);
  if (relaxed == 0) {
    EXPECT_LE(ub_a, opt.max_acceleration * (1 + 1e-6));
    EXPECT_LE(ub_j, 2 * opt.max_acceleration / h * (1 + 1e-6));
  }
}

// Jerk and spikes of q̈: third differences bounded, no isolated outliers.
double maxJerk(const JointTrajectory& tr) {
  double j = 0;
  for (int k = 0; k + 1 < tr.size(); ++k) j = std::max(j, ((tr.a[k + 1] - tr.a[k]) * tr.rate).cwiseAbs().maxCoeff());
  return j;
}

JointTrajectory run(const Robot& robot, const LandmarkMotion& motion, const IkOptions& opt, IkSummary& s,
                    const char* name) {
  JointTrajectory tr = solveIk(robot, motion, opt);
  s = summarize(robot, tr);
  print(name, s);
  if (std::getenv("MRAC_IK_DEBUG")) {
    const Model& m = robot.model;
    std::vector<std::pair<double, int>> worst;
    for (int j = 0; j < m.nv; ++j) {
      double amax = 0;
      for (int k = 0; k < tr.size(); ++k) amax = std::max(amax, std::abs(tr.a[k](j)));
      worst.push_back({amax, j});
    }
    std::sort(worst.rbegin(), worst.rend());
    int relaxed = 0, fallback = 0, notok = 0;
    for (const IkFrameStatus& st : tr.status)
      relaxed += st.acceleration_relaxed, fallback += st.qp_fallback, notok += !st.qp_ok;
    std::printf("    acceleration relaxed in %d steps, qp fallback %d, qp not ok %d\n", relaxed, fallback, notok);
    for (int i = 0; i < 4; ++i) {
      const int j = worst[i].second;
      int km = 0;
      for (int k = 0; k < tr.size(); ++k)
        if (std::abs(tr.a[k](j)) == worst[i].first) km = k;
      const IkFrameStatus& st = tr.status[km];
      std::printf("    |a| %.1f %s at k %d (vel lim %d, acc relaxed %d, torso rate %d clear %d height %d unreach %d)\n",
                  worst[i].first, j >= 6 ? m.joint_name[j - 5].c_str() : ("base" + std::to_string(j)).c_str(), km,
                  st.velocity_limited, st.acceleration_relaxed, st.torso_rate_limited, st.torso_clearance_limited,
                  st.torso_height_limited, st.legs_unreachable);
    }
  }
  return tr;
}

void reachable(const Robot& robot, const char* name, test::SyntheticMotionSpec spec = {}) {
  IkOptions opt;
  // Reachable means collision-free too: the ground truth keeps clear of the damper's influence zone.
  const test::SyntheticMotion gt = test::collisionFreeMotion(robot, spec, opt.collision_influence);
  const double gt_clear = gt.min_clearance;
  std::printf("    ground truth min clearance %.4f m\n", gt_clear);
  IkSummary s;
  const JointTrajectory tr = run(robot, gt.landmarks, opt, s, name);
  expectInvariants(robot, tr, opt, s, opt.collision_margin);
  if (gt_clear > opt.collision_influence) {
    EXPECT_LT(s.hand_error_median[0], kReachableMedian);
    EXPECT_LT(s.hand_error_median[1], kReachableMedian);
  }
  const double jerk = maxJerk(tr);
  std::printf("    max jerk %.1f\n", jerk);
}
}  // namespace

TEST(Cclik, ReachableMotionAsimo) { reachable(asimo(), "asimo reachable"); }

TEST(Cclik, ReachableMotionTalos) {
  MRAC_REQUIRE_CORPUS(corpus);
  reachable(formats::loadRobot(MRAC_MODELS_DIR "/talos"), "talos reachable");
}

TEST(Cclik, ReachableMotionH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  reachable(formats::loadRobot(MRAC_MODELS_DIR "/h1"), "h1 reachable");
}

namespace {
// Modifies the landmarks of a reachable motion frame by frame.
template <typename F>
LandmarkMotion edited(const Robot& robot, test::SyntheticMotionSpec spec, F edit) {
  LandmarkMotion m = test::syntheticMotion(robot, spec).landmarks;
  for (size_t k = 0; k < m.frames.size(); ++k) edit(static_cast<double>(k) / m.rate, m.frames[k]);
  return m;
}
constexpr int RH = static_cast<int>(Landmark::RHand), LH = static_cast<int>(Landmark::LHand),
              PV = static_cast<int>(Landmark::Pelvis);
}  // namespace

TEST(Cclik, UnreachableTargetsKeepEveryConstraint) {
  const Robot& r = asimo();
  // Hands 1.2 m in front of and above the pelvis, spinning: far beyond the 0.5 m arms.
  const LandmarkMotion motion = edited(r, {}, [](double t, LandmarkFrame& f) {
    f.p[RH] = f.p[PV] + Vec3(1.2, -0.3, 0.6 * std::sin(2 * t));
    f.p[LH] = f.p[PV] + Vec3(-0.8, 0.9, -0.7);
    f.R[RH] = exp3(Vec3(3 * t, 0, 1));
  });
  IkOptions opt;
  IkSummary s;
  const JointTrajectory tr = run(r, motion, opt, s, "asimo unreachable");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  EXPECT_GT(s.not_converged, s.samples / 2);  // reported, not hidden
  EXPECT_GT(s.hand_error_median[0], 0.3);
}

TEST(Cclik, TooFastTargetsAreVelocityLimited) {
  const Robot& r = asimo();
  test::SyntheticMotionSpec spec;
  spec.arm_frequency = 4.0;  // Hz: ~10 rad/s joint rates, above the 6–8 rad/s limits
  spec.arm_amplitude = 0.6;
  spec.torso_frequency = 2.0;
  const test::SyntheticMotion fast = test::syntheticMotion(r, spec);
  IkOptions opt;
  IkSummary s;
  const JointTrajectory tr = run(r, fast.landmarks, opt, s, "asimo too fast");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  int limited = 0;
  for (const IkFrameStatus& st : tr.status) limited += st.velocity_limited > 0 || st.torso_rate_limited ? 1 : 0;
  EXPECT_GT(limited, 10);
  EXPECT_GT(s.max_velocity_ratio, 0.8);  // it does use the range
}

// A joint whose velocity limit is high (a G1 arm: 37 rad/s) reaching its position limit fast: the
// damper ζ·distance alone would ask it to decelerate at ζ·q̇ (200 rad/s² at 10 rad/s), beyond ā, and
// the step would drop its acceleration bound (on G1 and CMU 13_26: arm steps up to 889 rad/s²). The
// damper gives way to ā instead; the braking curve still keeps the joint inside its limits.
TEST(Cclik, FastJointsApproachTheirLimitsWithinTheAccelerationBound) {
  Robot r = asimo();
  for (int j = 0; j < r.model.nj; ++j) r.model.velocity_limit[j] = r.velocity_bound[j] = 40.0;
  // The right hand thrown out to 1 m and back at 2.5 Hz: the elbow slams into its straight limit.
  const LandmarkMotion motion = edited(r, {}, [](double t, LandmarkFrame& f) {
    const double ramp = std::clamp(std::min(t, 4.0 - t) / 0.8, 0.0, 1.0);  // calm at both ends of the 4 s clip
    const double s = ramp * 0.5 * (1 - std::cos(2 * M_PI * 2.5 * t));
    f.p[RH] = f.p[PV] + Vec3(0.15 + 0.85 * s, -0.25, 0.25);
  });
  IkOptions opt;
  opt.collision_avoidance = false;  // the joint limits alone
  IkSummary s;
  const JointTrajectory tr = run(r, motion, opt, s, "asimo fast into limits");
  expectInvariants(r, tr, opt, s, -1.0);
  int limited = 0, relaxed = 0;
  for (const IkFrameStatus& st : tr.status) limited += st.limits_active > 0, relaxed += st.acceleration_relaxed;
  EXPECT_GT(limited, 50);  // the limits act
  EXPECT_EQ(relaxed, 0);
  double amax = 0;  // the output (smoothed) accelerations of the upper body
  for (int k = 0; k < tr.size(); ++k)
    for (int j = 0; j < r.model.nj; ++j)
      if (!std::count(r.feet[0].leg_joints.begin(), r.feet[0].leg_joints.end(), j) &&
          !std::count(r.feet[1].leg_joints.begin(), r.feet[1].leg_joints.end(), j))
        amax = std::max(amax, std::abs(tr.a[k](6 + j)));
  EXPECT_LE(amax, opt.max_acceleration * (1 + 1e-6));
  std::printf("    limits active in %d steps, acceleration relaxed in %d, max upper-body acceleration %.1f rad/s²\n",
              limited, relaxed, amax);
}

// A URDF without velocity limits (velocity="0", which urdfdom reads as none, or a continuous joint without
// a <limit>): the robot resolves the fallback once
// (Robot::velocity_bound = kFallbackVelocityLimit, docs/ik.md) and the IK keeps every joint under it,
// legs included; the feasibility check has no URDF limit to judge. The arms are driven at ~30 rad/s.
TEST(Cclik, JointsWithoutUrdfVelocityLimitsKeepToTheFallback) {
  std::ifstream in(MRAC_MODELS_DIR "/asimo/asimo.urdf");
  std::stringstream text;
  text << in.rdbuf();
  const std::string urdf = std::regex_replace(text.str(), std::regex(R"(velocity="[^"]*")"), "velocity=\"0\"");
  ASSERT_NE(urdf, text.str());
  const std::string path = ::testing::TempDir() + "asimo_no_velocity_limits.urdf";
  std::ofstream(path) << urdf;
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo", path);
  for (int j = 0; j < r.model.nj; ++j) {
    EXPECT_FALSE(std::isfinite(r.model.velocity_limit[j]));
    EXPECT_EQ(r.velocity_bound[j], kFallbackVelocityLimit);
  }
  for (int s = 0; s < 2; ++s)
    for (double v : makeLegChain(r, s).velocity_limit) EXPECT_EQ(v, kFallbackVelocityLimit);
  test::SyntheticMotionSpec spec;
  spec.arm_frequency = 8.0;
  spec.arm_amplitude = 0.6;
  IkOptions opt;
  opt.max_acceleration = 2000;  // rad/s²: not what holds them (at 80, 8 Hz swings stay under 6 rad/s)
  IkSummary sum;
  const JointTrajectory tr =
      run(r, test::syntheticMotion(r, spec).landmarks, opt, sum, "asimo, no URDF velocity limits");
  double vmax = 0;
  for (int k = 0; k < tr.size(); ++k)
    for (int j = 0; j < r.model.nj; ++j) vmax = std::max(vmax, std::abs(tr.v[k](6 + j)));
  EXPECT_LE(vmax, opt.velocity_scale * kFallbackVelocityLimit * (1 + 1e-6));
  EXPECT_GT(vmax, 0.8 * kFallbackVelocityLimit);  // the bound is what holds them
  EXPECT_EQ(sum.max_velocity_ratio, 0.0);  // no URDF limit to compare with
  std::remove(path.c_str());
}

TEST(Cclik, SelfCollidingTargetsKeepTheMargin) {
  const Robot& r = asimo();
  // Each hand driven through the torso to the opposite hip and back; the elbows across the chest.
  const LandmarkMotion motion = edited(r, {}, [](double t, LandmarkFrame& f) {
    const double s = 0.5 * (1 - std::cos(2.0 * t));
    const Vec3 pr = f.p[PV] + Vec3(0.02, 0.10, -0.05), pl = f.p[PV] + Vec3(0.02, -0.10, 0.15);
    f.p[RH] = (1 - s) * f.p[RH] + s * pr;
    f.p[LH] = (1 - s) * f.p[LH] + s * pl;
    f.p[static_cast<int>(Landmark::RElbow)] = f.p[PV] + Vec3(0.0, 0.05, 0.2);
  });
  IkOptions opt;
  IkSummary s;
  const JointTrajectory tr = run(r, motion, opt, s, "asimo self-colliding");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  int constrained = 0;
  for (const IkFrameStatus& st : tr.status) constrained += st.collision_active > 0 ? 1 : 0;
  EXPECT_GT(constrained, 50);
  std::printf("    max jerk %.1f\n", maxJerk(tr));
}

TEST(Cclik, CrouchAndJumpAreClampedToTheLegsReach) {
  const Robot& r = asimo();
  test::SyntheticMotionSpec spec;
  spec.duration = 6.0;
  spec.arm_amplitude = 0.2;
  // The pelvis drops 45 cm (a deep squat) and then rises 30 cm (a jump).
  const LandmarkMotion motion = edited(r, spec, [](double t, LandmarkFrame& f) {
    const double dz =
        t < 3 ? -0.45 * std::pow(std::sin(M_PI * t / 3), 2) : 0.30 * std::pow(std::sin(M_PI * (t - 3) / 3), 2);
    for (int l = 0; l < kLandmarkCount; ++l) f.p[l].z() += dz;
  });
  IkOptions opt;
  IkSummary s;
  const JointTrajectory tr = run(r, motion, opt, s, "asimo crouch and jump");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  EXPECT_GT(s.torso_limited, 100);
  // Knees never straighter than the margin, leg joints inside their limits.
  const LegChain legs[2] = {makeLegChain(r, kRight), makeLegChain(r, kLeft)};
  double min_knee = 1e9, z_min = 1e9, z_max = -1e9;
  for (int k = 0; k < tr.size(); ++k) {
    for (const LegChain& leg : legs) min_knee = std::min(min_knee, leg.knee_sign * tr.q[k](7 + leg.joints[leg.knee]));
    z_min = std::min(z_min, tr.q[k](2));
    z_max = std::max(z_max, tr.q[k](2));
  }
  std::printf("    torso height %.3f .. %.3f m (standing %.3f), min knee %.3f rad (margin %.2f)\n", z_min, z_max,
              r.standing_q(2), min_knee, opt.torso.knee_margin);
  EXPECT_GE(min_knee, opt.torso.knee_margin - 1e-3);
  EXPECT_LT(z_min, r.standing_q(2) - 0.2);  // it does crouch
  EXPECT_LT(z_max, r.standing_q(2) + 0.01);  // but cannot jump
}

// A config's ik_locked_joints (the Unitree G1's waist roll and pitch, models/g1) stay at the standing
// posture through a clip whose targets would move them; the other joints still track.
TEST(Cclik, LockedJointsStayAtTheStandingPosture) {
  Robot r = asimo();
  const int neck = r.model.jointIndex("neck_yaw"), elbow = r.model.jointIndex("r_elbow");
  ASSERT_GE(neck, 0);
  ASSERT_GE(elbow, 0);
  test::SyntheticMotionSpec spec;
  spec.arm_amplitude = 0.5;
  const LandmarkMotion motion = test::syntheticMotion(r, spec).landmarks;
  IkOptions opt;
  IkSummary s;
  const JointTrajectory free_run = run(r, motion, opt, s, "asimo neck free");
  r.ik_locked.assign(static_cast<size_t>(r.model.nj), 0);
  r.ik_locked[static_cast<size_t>(neck)] = 1;
  const JointTrajectory tr = run(r, motion, opt, s, "asimo neck locked");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  double neck_free = 0, neck_locked = 0, elbow_range = 0;
  for (int k = 0; k < tr.size(); ++k) {
    neck_free = std::max(neck_free, std::abs(free_run.q[k](7 + neck) - r.standing_q(7 + neck)));
    neck_locked = std::max(neck_locked, std::abs(tr.q[k](7 + neck) - r.standing_q(7 + neck)));
    elbow_range = std::max(elbow_range, std::abs(tr.q[k](7 + elbow) - r.standing_q(7 + elbow)));
  }
  EXPECT_GT(neck_free, 0.05);  // the targets do move it
  EXPECT_LT(neck_locked, 1e-12);
  EXPECT_GT(elbow_range, 0.05);
}

TEST(Cclik, MissingLandmarksDisableTheirTasks) {
  const Robot& r = asimo();
  const LandmarkMotion motion = edited(r, {}, [](double, LandmarkFrame& f) {
    f.valid[LH] = false;
    f.valid[static_cast<int>(Landmark::LElbow)] = false;
    f.valid[PV] = false;  // the torso stays where it is
  });
  IkSummary s;
  const JointTrajectory tr = run(r, motion, IkOptions(), s, "asimo missing landmarks");
  for (const IkFrameStatus& st : tr.status) EXPECT_EQ(st.hand_error[1], -1);
  EXPECT_LT(s.hand_error_median[0], 0.05);  // right hand still tracked (relative to the held torso)
  double drift = 0;
  for (int k = 0; k < tr.size(); ++k) drift = std::max(drift, (tr.q[k].head<3>() - r.standing_q.head<3>()).norm());
  EXPECT_LT(drift, 1e-5);  // the held torso (the soft height limit moves standing by < 1 µm)
}

TEST(Cclik, BadOptionsAndInputsAreRejected) {
  const Robot& r = asimo();
  IkOptions o;
  o.rate = -1;
  EXPECT_THROW(
      {
        try {
          Cclik ik(r, o);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("IkOptions.rate"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  o = IkOptions();
  o.collision_influence = o.collision_margin;
  EXPECT_THROW(Cclik(r, o), std::invalid_argument);
  o = IkOptions();
  o.smoothing_degree = 2;
  EXPECT_THROW(solveIk(r, test::syntheticMotion(r, {}).landmarks, o), std::invalid_argument);
  LandmarkMotion empty;
  empty.rate = 30;
  EXPECT_THROW(solveIk(r, empty, IkOptions()), std::invalid_argument);
  Cclik ik(r, IkOptions());
  EXPECT_THROW(ik.reset(VecX::Zero(3)), std::invalid_argument);
}

TEST(Cclik, StreamingStepsTrackTheTargets) {
  // The streaming interface on its own: reset, then one step per control period.
  const Robot& r = asimo();
  IkOptions opt;
  const test::SyntheticMotion gt = test::collisionFreeMotion(r, {}, opt.collision_influence);
  Cclik ik(r, opt);
  ik.reset(r.standing_q);
  const LandmarkInterpolator interp(gt.landmarks, robotLandmarks(r, r.standing_q), 0.0);
  LandmarkFrame f;
  double worst = 0;
  int converged = 0, steps = 0;
  for (int k = 1; k <= 800; ++k, ++steps) {
    interp.at(k / opt.rate, f);
    ik.step(f);
    converged += ik.status().converged ? 1 : 0;
    for (int h = 0; h < 2; ++h) worst = std::max(worst, ik.status().hand_error[h]);
  }
  std::printf("    streaming: %d of %d steps converged, worst hand error %.2e m\n", converged, steps, worst);
  EXPECT_EQ(converged, steps);
  EXPECT_LT(worst, 0.01);
}

TEST(Cclik, OtherControlRatesAndWorldAnchoredTasks) {
  const Robot& r = asimo();
  IkOptions probe;
  const test::SyntheticMotion gt = test::collisionFreeMotion(r, {}, probe.collision_influence);
  for (double rate : {100.0, 500.0}) {
    IkOptions opt;
    opt.rate = rate;
    IkSummary s;
    const JointTrajectory tr = run(r, gt.landmarks, opt, s, rate == 100 ? "asimo at 100 Hz" : "asimo at 500 Hz");
    EXPECT_NEAR(tr.rate, rate, 0);
    // The lead-in, the clip, the lead-out, the return to standing (at least 1 s) and the hold.
    EXPECT_GE(tr.size(), static_cast<int>(std::floor(
                             (opt.lead_in + opt.lead_in_ramp + 4.0 + opt.lead_out + 1.0 + opt.hold) * rate + 1e-9)) +
                             1);
    expectInvariants(r, tr, opt, s, opt.collision_margin);
    EXPECT_LT(s.hand_error_median[0], kReachableMedian);
  }
  IkOptions world;
  world.tasks_relative_to_pelvis = false;  // arms compensate the torso's deviations in the world
  IkSummary s;
  const JointTrajectory tr = run(r, gt.landmarks, world, s, "asimo world-anchored");
  expectInvariants(r, tr, world, s, world.collision_margin);
  EXPECT_LT(s.hand_error_median[0], kReachableMedian);
}

TEST(Cclik, LeadInBlendsFromTheStandingPostureToTheFirstFrame) {
  // A clip that starts mid-motion with the arms far from the standing posture.
  const Robot& r = asimo();
  test::SyntheticMotionSpec spec;
  spec.duration = 6.0;
  spec.ramp = 0.5;
  spec.arm_amplitude = 0.6;
  IkOptions opt;
  test::SyntheticMotion gt = test::collisionFreeMotion(r, spec, opt.collision_influence);
  const int skip = static_cast<int>(2.0 * spec.rate);
  gt.landmarks.frames.erase(gt.landmarks.frames.begin(), gt.landmarks.frames.begin() + skip);
  IkSummary s;
  const JointTrajectory tr = run(r, gt.landmarks, opt, s, "asimo lead-in");
  expectInvariants(r, tr, opt, s, opt.collision_margin);
  // After the lead-in the hands are on their targets.
  std::vector<double> after;
  for (int k = static_cast<int>((opt.lead_in + opt.lead_in_ramp + 0.2) * opt.rate); k < tr.size(); ++k)
    after.push_back(tr.status[k].hand_error[0]);
  std::sort(after.begin(), after.end());
  std::printf("    after the lead-in: median hand error %.2f cm\n", 100 * after[after.size() / 2]);
  EXPECT_LT(after[after.size() / 2], 0.01);
  EXPECT_NEAR(tr.lead_in, opt.lead_in + opt.lead_in_ramp, 0);
}

TEST(Cclik, AdversarialTargetsKeepEveryConstraintOnTalosAndH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const char* name : {"talos", "h1"}) {
    const Robot r = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/" + name);
    IkOptions opt;
    test::SyntheticMotionSpec spec;
    spec.duration = 5.0;
    // Unreachable and self-colliding hands, a squat and a jump, a fast torso.
    const LandmarkMotion motion = edited(r, spec, [](double t, LandmarkFrame& f) {
      const double s = 0.5 * (1 - std::cos(2.0 * t));
      f.p[RH] = (1 - s) * f.p[RH] + s * (f.p[PV] + Vec3(0.02, 0.12, -0.05));
      f.p[LH] = f.p[PV] + Vec3(1.2, 0.5, 0.5 * std::sin(3 * t));
      const double dz = t < 2.5 ? -0.35 * std::pow(std::sin(M_PI * t / 2.5), 2)
                                : 0.25 * std::pow(std::sin(M_PI * (t - 2.5) / 2.5), 2);
      for (int l = 0; l < kLandmarkCount; ++l) f.p[l] += Vec3(0.08 * std::sin(4 * t), 0.06 * std::sin(5 * t), dz);
      f.R[PV] = exp3(Vec3(0.3 * std::sin(3 * t), 0.2 * std::sin(2 * t), 0.5 * std::sin(t))) * f.R[PV];
    });
    IkSummary s;
    const JointTrajectory tr = run(r, motion, opt, s, (std::string(name) + " adversarial").c_str());
    expectInvariants(r, tr, opt, s, opt.collision_margin);
    const LegChain legs[2] = {makeLegChain(r, kRight), makeLegChain(r, kLeft)};
    double min_knee = 1e9;
    for (int k = 0; k < tr.size(); ++k)
      for (const LegChain& leg : legs) min_knee = std::min(min_knee, leg.knee_sign * tr.q[k](7 + leg.joints[leg.knee]));
    std::printf("    min knee %.3f rad\n", min_knee);
    EXPECT_GE(min_knee, opt.torso.knee_margin - 1e-3) << name;
  }
}
