// Filter fidelity (issue 11, item 3): regression tests for what a reading of the filter against the
// paper found. Each test names the quantity it measures; docs/filter.md has the numbers before and
// after each fix.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>

#include "filter_fixture.hpp"
#include "mrac/com.hpp"
#include "mrac/filter/force_distribution_optimal.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/filter/synchronisation.hpp"
#include "mrac/filter/zmp_preview.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/double_support.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/rnea.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {
const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

// The synthetic reference of test_filter.cpp (arms swinging 0.7 rad at 0.8 Hz, waist yaw, torso
// sway; its ZMP leaves the shrunk support by centimetres at speed 1), optionally with the whole
// motion turned by `yaw` about the world z axis and lifted by `lift` (the ground then at z = lift).
std::vector<test::ReferenceStep> syntheticReference(const Robot& r, double duration, double speed, double dt,
                                                    double yaw = 0.0, double lift = 0.0) {
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2.0 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("l_shoulder_pitch"), 0.7, 2.0 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("waist_yaw"), 0.4, 2.0 * M_PI * 0.5 * speed, 0.3}};
  const Vec3 torso_amp(0.03, 0.02, 0.0);
  const Mat3 Rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  std::vector<test::ReferenceStep> out;
  for (int k = 0; k * dt < duration; ++k) {
    test::ReferenceStep s = test::referenceAt(r, d, waves, torso_amp, 2.0 * M_PI * 0.7 * speed, k * dt);
    // The base's twist and acceleration are in body coordinates: a rigid motion of the whole
    // reference changes the base pose only.
    const Pose X = basePose(s.q);
    setBasePose(Pose(Rz * X.R, Rz * X.p + Vec3(0, 0, lift)), s.q);
    out.push_back(s);
  }
  return out;
}

std::vector<FilterStep> runFilter(const Robot& r, const FilterOptions& o, const std::vector<test::ReferenceStep>& ref) {
  MracFilter f(r, o);
  f.reset(ref[0].q, ref[0].v);
  std::vector<FilterStep> steps;
  for (const auto& s : ref) {
    steps.push_back(f.step(s.q, s.v, s.a));
    if (steps.back().lost) break;
  }
  return steps;
}

ik::JointTrajectory trajectoryOf(const std::vector<test::ReferenceStep>& ref, double rate) {
  ik::JointTrajectory tr;
  tr.rate = rate;
  for (const auto& s : ref) {
    tr.q.push_back(s.q);
    tr.v.push_back(s.v);
    tr.a.push_back(s.a);
  }
  return tr;
}

using test::feetOf;
using test::sumWrenches;
}  // namespace

// ---- 1. A small modification is kept and resynchronised, not snapped away.

// One modifying step of Δ̈ = 0.1 m/s² (half the default bound ẍ_s = 0.2) leaves Δ = u dt², Δ̇ = u dt.
// The synchronisation must bring that back with accelerations within ẍ_s, not zero it in one step
// (a jump of Δ̇ by u dt and of Δ by u dt², i.e. the modification discarded).
TEST(Synchronisation, SmallModificationIsResynchronisedNotSnapped) {
  const FilterOptions o;
  const double dt = o.dt, a_s = o.sync_accel(3);
  for (const double u0 : {0.1, -0.05, 0.19}) {
    double x = u0 * dt * dt, xd = u0 * dt;
    bool done = false;
    int steps = 0;
    double snapped = 0;
    while (steps < 10000) {
      const double u = bangBang(x, xd, a_s, dt, o.sync_tolerance, done);
      if (done) {
        snapped = std::max(std::abs(x), std::abs(xd) * dt);
        break;
      }
      EXPECT_LE(std::abs(u), a_s + 1e-12);
      xd += u * dt;
      x += xd * dt;
      ++steps;
    }
    std::printf("u0 = %+.2f m/s^2: resynchronised in %d steps, snapped |dx| %.3g m\n", u0, steps, snapped);
    ASSERT_TRUE(done);
    EXPECT_GE(steps, 1) << "the modification was snapped away at once";
    EXPECT_LE(snapped, 1e-12) << "the end-game lands on zero; the snap only removes roundoff";
  }
}

// From seeded random states: the bound holds on every step, the component lands on zero (roundoff
// left) within 4 steps of the continuous minimum time, and the end-game does not chatter (at most
// three sign changes of the acceleration: accelerate, decelerate, the two-step landing).
TEST(Synchronisation, BangBangLandsOnZeroWithinTheBound) {
  const double dt = 0.005;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int worst_extra = -1000;
  for (int trial = 0; trial < 2000; ++trial) {
    const double a_s = trial % 2 ? 0.2 : 0.5;
    const double scale = std::pow(10.0, -1.0 - 5.0 * (trial % 7) / 6.0);  // 0.1 m down to 1e-6 m
    const double x0 = scale * U(rng), v0 = std::sqrt(a_s * scale) * U(rng);
    double x = x0, xd = v0, prev = 0;
    bool done = false;
    int steps = 0, flips = 0;
    while (steps < 100000) {
      const double u = bangBang(x, xd, a_s, dt, FilterOptions().sync_tolerance, done);
      if (done) break;
      ASSERT_LE(std::abs(u), a_s * (1 + 1e-12)) << x0 << " " << v0;
      if (u * prev < 0) ++flips;
      if (u != 0) prev = u;
      xd += u * dt;
      x += xd * dt;
      ++steps;
    }
    ASSERT_TRUE(done) << x0 << " " << v0;
    const int extra = steps - static_cast<int>(std::ceil(bangBangTime(x0, v0, a_s) / dt));
    worst_extra = std::max(worst_extra, extra);
    EXPECT_LE(extra, 4) << x0 << " " << v0;
    EXPECT_LE(flips, 3) << x0 << " " << v0;
  }
  std::printf("2000 random states: at most %d steps beyond the continuous minimum time\n", worst_extra);
}

// On the fast synthetic motion every modifying step that follows a modifying step has Δ ≠ 0 (the
// modification accumulates), and the report states a non-zero torso shift.
TEST(MracFilter, ModifyingStepsKeepTheirTorsoOffset) {
  const Robot& r = asimo();
  FilterOptions o;
  for (const double speed : {0.85, 1.0}) {
    const auto ref = syntheticReference(r, 4.0, speed, o.dt);
    const auto steps = runFilter(r, o, ref);
    int modifying = 0, zero = 0;
    for (size_t k = 1; k < steps.size(); ++k)
      if (steps[k].mode == FilterMode::Modifying && steps[k - 1].mode == FilterMode::Modifying) {
        ++modifying;
        zero += steps[k].delta.isZero(0.0);
      }
    std::printf("speed %.2f: %d modifying steps after a modifying step, %d of them with delta exactly 0\n", speed,
                modifying, zero);
    EXPECT_GT(modifying, 0) << "the motion must need modification for this test to mean anything";
    EXPECT_EQ(zero, 0);
    ClipOutput out;
    PipelineOptions po;
    po.preview = PreviewMode::Off;  // the filter's own modification (the preview would spare it at 1×)
    filterTrajectory(r, trajectoryOf(ref, 1.0 / o.dt), po, out);
    ASSERT_GT(out.report.modified_time, 0.0);
    EXPECT_GT(out.report.max_torso_shift, 0.0);
    for (const auto& why : out.report.reasons) {
      std::printf("  %s\n", why.c_str());
      EXPECT_EQ(why.find("by up to 0.0 cm"), std::string::npos) << why;
    }
  }
}

// ---- 2. The synchronisation starts when the reference ZMP is back inside (paper §V-C, §VII).

// Before the fix the bang-bang ran whenever Δ ≠ 0: at speed 1, on 78 of the 87 steps whose reference
// ZMP was outside the shrunk support.
TEST(MracFilter, SynchronisationWaitsForTheReferenceZmp) {
  const Robot& r = asimo();
  const FilterOptions o;
  const auto steps = runFilter(r, o, syntheticReference(r, 4.0, 1.0, o.dt));
  int outside = 0, early = 0, synchronising = 0;
  for (const auto& s : steps) {
    const bool active = !s.sync_acceleration.isZero(0.0);
    if (s.reference_distance > 1e-7) {
      ++outside;
      early += active;
    } else {
      synchronising += active;
    }
  }
  std::printf(
      "%d steps with the reference ZMP outside: %d of them synchronising; %d synchronising steps with the "
      "reference inside\n",
      outside, early, synchronising);
  EXPECT_GT(outside, 0);
  EXPECT_EQ(early, 0);
  EXPECT_GT(synchronising, 0);
  // SyncStart::Always (synchronise whenever Δ ≠ 0, the commanded ZMP guarding it) does act while the
  // reference ZMP is outside.
  FilterOptions always = o;
  always.sync_start = SyncStart::Always;
  int active_outside = 0;
  for (const auto& s : runFilter(r, always, syntheticReference(r, 4.0, 1.0, o.dt)))
    active_outside += s.reference_distance > 1e-7 && !s.sync_acceleration.isZero(0.0);
  std::printf("SyncStart::Always: synchronising on %d steps with the reference ZMP outside\n", active_outside);
  EXPECT_GT(active_outside, 0);
}

// ---- 3. The result does not depend on the robot's heading.

TEST(MracFilter, TorsoOffsetDoesNotDependOnHeading) {
  const Robot& r = asimo();
  const FilterOptions o;
  const auto a = runFilter(r, o, syntheticReference(r, 4.0, 1.0, o.dt));
  const auto b = runFilter(r, o, syntheticReference(r, 4.0, 1.0, o.dt, 0.7));
  ASSERT_EQ(a.size(), b.size());
  double max_a = 0, max_b = 0, worst = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    const double na = a[k].delta.tail<3>().norm(), nb = b[k].delta.tail<3>().norm();
    max_a = std::max(max_a, na);
    max_b = std::max(max_b, nb);
    worst = std::max(worst, std::abs(na - nb));
  }
  std::printf(
      "largest torso offset %.4f cm (heading 0), %.4f cm (heading 0.7 rad); largest per-step difference %.3g m\n",
      100 * max_a, 100 * max_b, worst);
  EXPECT_GT(max_a, 1e-3) << "the motion must be modified for this test to mean anything";
  // Per-axis in the world frame they differed by 1.4 cm. With the stance frame the runs differ only by
  // the support hull's 1e-9 m grid, amplified to 1.5e-6 m in the last steps before a leg reaches its
  // limit (ẍ_s = 1 m/s², at 3.94 s); 4e-9 m when the run is not lost.
  EXPECT_LT(worst, 1e-5);
}

// ---- 4. A support margin of half the foot or more is refused.

TEST(FilterOptionsValidation, MarginOfHalfTheFootIsRefused) {
  const Robot& r = asimo();
  double width = INFINITY;  // the bundled robot's soles are rectangles
  for (int s = 0; s < 2; ++s) {
    Vec2 lo = r.config.feet[s].sole_polygon[0], hi = lo;
    for (const auto& v : r.config.feet[s].sole_polygon) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    width = std::min({width, hi.x() - lo.x(), hi.y() - lo.y()});
  }
  FilterOptions o;
  o.support_margin = 0.5 * width;
  try {
    MracFilter f(r, o);
    ADD_FAILURE() << "a margin of half the foot (" << o.support_margin << " m) was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    std::printf("%s\n", msg.c_str());
    EXPECT_NE(msg.find("support_margin"), std::string::npos) << msg;
    std::ostringstream w;
    w << width;
    EXPECT_NE(msg.find(w.str()), std::string::npos) << "the message gives the foot size: " << msg;
  }
  o.support_margin = 0.5 * width - 1e-3;
  EXPECT_NO_THROW(MracFilter(r, o));
  o.support_margin = -0.01;
  EXPECT_THROW(MracFilter(r, o), std::invalid_argument);
}

// ---- 5. Every foot ZMP of the geometric split lies on its sole, single-foot branches included.

TEST(ForceDistribution, SingleFootZmpIsClampedToItsSole) {
  FootContact feet[2];
  feetOf(asimo(), 0.0, feet);
  const ConvexPolygon& right = feet[0].sole_polygon;
  double y_min = INFINITY;
  for (int i = 0; i < right.size(); ++i) y_min = std::min(y_min, right.vertex(i).y());
  // (a) single support, the net ZMP 3 cm beside the sole (as the unfiltered reference's can be when
  // its torques are computed); (b) double support, the net ZMP 3 cm outside the right sole's outer
  // edge: the split gives everything to the right foot.
  for (const bool single : {true, false}) {
    FootContact f[2] = {feet[0], feet[1]};
    f[1].in_contact = !single;
    const Vec3 p(0.02, y_min - 0.03, 0.0);
    const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(5, -8, 520), Vec3(0, 0, 0.4));
    Distribution d;
    distributeGeometric(f_net, p, f, d);
    const double outside = right.signedDistance(d.foot[0].zmp.head<2>());
    std::printf("%s: right foot ZMP %.4f m outside its sole (status %s)\n",
                single ? "single support" : "double support", outside, distributionStatusName(d.status));
    EXPECT_LE(outside, 1e-9);
    EXPECT_NE(d.status, DistributionStatus::SingleFoot) << "a clamped split is not the exact single-foot one";
  }
  // (c) double support, a lateral force that puts the roll-free ZMP of eq. 41 beyond the right sole's
  // outer edge, the net ZMP between that edge and the left foot's ZMP: after clamping both foot ZMPs
  // lie on their soles, the net ZMP between them, and the wrenches still sum to the net one (a guard:
  // the old order, clamp after the between test, also got this one right).
  const Vec3 p(0.02, y_min + 0.005, 0.0);
  const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(0, 700, 520), Vec3(0, 0, 0.4));
  Distribution d;
  distributeGeometric(f_net, p, feet, d);
  const double err = (sumWrenches(d) - f_net).norm();
  std::printf("lateral force: foot ZMPs %.4f, %.4f m outside their soles, wrench sum error %.3g (status %s)\n",
              feet[0].sole_polygon.signedDistance(d.foot[0].zmp.head<2>()),
              feet[1].sole_polygon.signedDistance(d.foot[1].zmp.head<2>()), err, distributionStatusName(d.status));
  for (int s = 0; s < 2; ++s) EXPECT_LE(feet[s].sole_polygon.signedDistance(d.foot[s].zmp.head<2>()), 1e-9) << s;
  EXPECT_LT(err, 1e-9);
}

// The least foot share (stepping: a landed foot kept loaded): the net ZMP on the right sole 4 cm from its
// outer edge, the split giving the left foot nothing; raised to 10 %: the left foot carries 10 % of the
// vertical force, the foot ZMPs on their soles and collinear with the net ZMP, the wrenches summing to
// the net one exactly. The net ZMP 2 mm from the right sole's outer edge: only as much as the sole allows
// (less than 10 %, more than 0). Nothing with share 0, a foot off the ground, or a foot already loaded.
TEST(ForceDistribution, MinimumShareKeepsTheNetWrenchAndBothFeetLoaded) {
  FootContact feet[2];
  feetOf(asimo(), 0.0, feet);
  const ConvexPolygon& right = feet[0].sole_polygon;
  double y_min = INFINITY, y_max = -INFINITY;
  for (int i = 0; i < right.size(); ++i) {
    y_min = std::min(y_min, right.vertex(i).y());
    y_max = std::max(y_max, right.vertex(i).y());
  }
  const double x = right.centroid().x();
  for (const bool full : {true, false}) {
    const Vec3 p(x, y_min + (full ? 0.04 : 0.002), 0.0);  // on the right sole, 4 cm or 2 mm from its outer edge
    const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(5, -8, 520), Vec3(0, 0, 0.4));
    Distribution d;
    distributeGeometric(f_net, p, feet, d);
    ASSERT_LT(d.foot[1].force.z(), 1e-9) << "the paper's split leaves the left foot unloaded";
    keepMinimumShare(f_net, p, feet, 0.1, d);
    const double share = d.foot[1].force.z() / 520.0;
    const Vec2 a = d.foot[0].zmp.head<2>() - p.head<2>(), b = d.foot[1].zmp.head<2>() - p.head<2>();
    std::printf("net ZMP %.3f m inside the right sole: left share %.3f, wrench sum error %.2e\n",
                -right.signedDistance(p.head<2>()), share, (sumWrenches(d) - f_net).norm());
    EXPECT_TRUE(d.share_raised);
    EXPECT_LT((sumWrenches(d) - f_net).norm(), 1e-9);
    for (int s = 0; s < 2; ++s) EXPECT_LE(feet[s].sole_polygon.signedDistance(d.foot[s].zmp.head<2>()), 1e-9) << s;
    EXPECT_NEAR(a.x() * b.y() - a.y() * b.x(), 0.0, 1e-12) << "collinear";
    EXPECT_LE(a.dot(b), 0.0) << "the net ZMP between the foot ZMPs";
    if (full)
      EXPECT_NEAR(share, 0.1, 1e-9);
    else {
      EXPECT_GT(share, 0.0);
      EXPECT_LT(share, 0.1);  // the right sole's outer edge limits it
    }
  }
  const Vec3 p(x, y_min + 0.04, 0.0);
  const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(5, -8, 520), Vec3(0, 0, 0.4));
  Distribution d, d0;
  distributeGeometric(f_net, p, feet, d0);
  d = d0;
  keepMinimumShare(f_net, p, feet, 0.0, d);
  EXPECT_FALSE(d.share_raised);
  EXPECT_EQ(d.foot[1].force, d0.foot[1].force);
  FootContact one[2] = {feet[0], feet[1]};
  one[1].in_contact = false;
  keepMinimumShare(f_net, p, one, 0.1, d);
  EXPECT_FALSE(d.share_raised);
  const Vec3 mid = 0.5 * (feet[0].sole.p + feet[1].sole.p);  // between the soles: both loaded already
  const Vec6 f_mid = wrenchAtWorldOrigin(mid, Vec3(0, 0, 520), Vec3::Zero());
  distributeGeometric(f_mid, mid, feet, d);
  d0 = d;
  keepMinimumShare(f_mid, mid, feet, 0.1, d);
  EXPECT_FALSE(d.share_raised);
  EXPECT_EQ(d.foot[0].force, d0.foot[0].force);
}

// ---- 6. After a lost step the reference is counted against both the true and the shrunk support.

// The synthetic reference at 1.2x through a filter whose offset guard loses it early, at the first
// large modification (2.2 s of 4 s).
struct LostEarly {
  PipelineOptions po;
  std::vector<test::ReferenceStep> ref;
  ClipOutput out;
  explicit LostEarly(const Robot& r) {
    po.filter.max_torso_offset = 0.002;
    ref = syntheticReference(r, 4.0, 1.2, po.filter.dt);
    filterTrajectory(r, trajectoryOf(ref, 1.0 / po.filter.dt), po, out);
  }
};

TEST(Feasibility, ReferenceAfterALostStepCountsAgainstBothSupports) {
  const Robot& r = asimo();
  const LostEarly lost(r);
  const PipelineOptions& po = lost.po;
  const double dt = po.filter.dt;
  const auto& ref = lost.ref;
  const ClipOutput& out = lost.out;
  const FeasibilityReport& rep = out.report;
  ASSERT_TRUE(rep.lost);
  ASSERT_GT(out.result.steps(), 0);
  // Independently: the reference ZMP of every step against the polygons the filter used.
  MracFilter f(r, po.filter);
  f.reset(ref[0].q, ref[0].v);
  const FilterStep& s0 = f.step(ref[0].q, ref[0].v, ref[0].a);
  const ConvexPolygon support = s0.support, shrunk = s0.support_shrunk;
  Data d(r.model);
  double out_true = 0, out_shrunk = 0, out_true_after = 0;
  for (size_t k = 0; k < ref.size(); ++k) {
    const ZmpResult z = computedZmp(r.model, d, ref[k].q, ref[k].v, ref[k].a, po.filter.min_normal_force);
    const bool t = !z.supported || support.signedDistance(z.p.head<2>()) > 0;
    out_true += t * dt;
    out_shrunk += (!z.supported || shrunk.signedDistance(z.p.head<2>()) > 0) * dt;
    if (static_cast<int>(k) >= out.result.steps()) out_true_after += t * dt;
  }
  std::printf(
      "lost at %.3f s; reference outside the support %.3f s (report %.3f s), outside the shrunk support "
      "%.3f s (report %.3f s)\n  %s\n",
      rep.lost_at, out_true, rep.reference_time_outside_true, out_shrunk, rep.reference_time_outside,
      rep.reasons.empty() ? "" : rep.reasons[0].c_str());
  ASSERT_GT(out_true_after, 0.0)
      << "the reference must leave the true support after the loss for this test to mean anything";
  EXPECT_NEAR(rep.reference_time_outside_true, out_true, 1e-9);
  EXPECT_NEAR(rep.reference_time_outside, out_shrunk, 1e-9);
}

// What the reference asks of the joints off the legs is counted over the whole clip, past the lost step
// too, and a lost clip names the joints whose torque limit it exceeds. Independently: their torques are
// the free-space inverse dynamics of the reference (the subtree of a joint off the legs holds no foot,
// so the ground wrench does not reach it), here with the torque limits lowered so that the shoulders
// exceed theirs and the legs (whose reference torques depend on a split the filter changes) are not named.
TEST(Feasibility, ReferenceTorquesPastALostStepAndTheJointsTheyBreak) {
  Robot r = asimo();
  for (int j = 0; j < r.model.nj; ++j) r.model.effort_limit[j] = 1.0;  // every joint over: only the off-leg ones named
  const LostEarly lost(r);
  const auto& ref = lost.ref;
  const ClipOutput& out = lost.out;
  const FeasibilityReport& rep = out.report;
  ASSERT_TRUE(rep.lost);
  const int lost_step = out.result.steps();
  Data d(r.model);
  std::vector<double> before(r.model.nj, 0.0), whole(r.model.nj, 0.0);
  for (size_t k = 0; k < ref.size(); ++k) {
    rnea(r.model, d, ref[k].q, ref[k].v, ref[k].a);
    for (int j = 0; j < r.model.nj; ++j) {
      const double use = std::abs(d.tau(r.model.jointV(j))) / r.model.effort_limit[j];
      whole[j] = std::max(whole[j], use);
      if (static_cast<int>(k) < lost_step) before[j] = std::max(before[j], use);
    }
  }
  int later = 0, legs = 0;
  for (int j = 0; j < r.model.nj; ++j) {
    const JointUse& u = rep.joints[j];
    if (u.leg) {
      ++legs;
      continue;
    }
    EXPECT_NEAR(u.reference_torque, whole[j], 1e-9 * std::max(1.0, whole[j])) << u.name;
    later += whole[j] > before[j] * (1 + 1e-6);
  }
  EXPECT_EQ(legs, 12);  // ASIMO's two 6-joint legs
  ASSERT_GT(later, 0) << "some joint must ask more after the loss than before for this test to mean anything";
  std::string said;
  for (const std::string& why : rep.reasons)
    if (why.rfind("the reference itself, before any balancing", 0) == 0) said = why;
  std::printf("lost at step %d of %zu; %d joints off the legs peak after the loss\n  %s\n", lost_step, ref.size(),
              later, said.c_str());
  EXPECT_NE(said.find("joints off the legs"), std::string::npos) << said;
  EXPECT_NE(said.find("shoulder"), std::string::npos) << said;
  for (const ResolvedFoot& f : r.feet)
    for (int j : f.leg_joints) EXPECT_EQ(said.find(rep.joints[j].name + " "), std::string::npos) << rep.joints[j].name;
}

// ---- 7. The ground is where the standing soles are, not at z = 0.

// The linear inverted pendulum on a ground at height h: x_zmp = x_com − (z_com − h) a / g, on z = h.
TEST(Zmp, LinearInvertedPendulumOnARaisedGround) {
  ModelDescription d;
  d.source = "point mass";
  LinkDescription l;
  l.name = "body";
  l.has_inertial = true;
  l.mass = 50.0;
  l.inertia = Mat3::Identity() * 1e-6;
  d.links.push_back(l);
  const Model m = compileModel(d);
  Data data(m);
  const double h = 0.35;
  VecX q = neutralConfiguration(m);
  q.head<3>() = Vec3(0.1, -0.05, h + 0.8);
  const VecX v = VecX::Zero(m.nv);
  for (double a : {-3.0, 0.5, 2.0}) {
    VecX acc = VecX::Zero(m.nv);
    acc(3) = a;
    acc(4) = 0.5 * a;
    const ZmpResult z = computedZmp(m, data, q, v, acc, kMinNormalForce, h);
    ASSERT_TRUE(z.supported);
    EXPECT_NEAR(z.p.x(), 0.1 - 0.8 * a / 9.81, 1e-12);
    EXPECT_NEAR(z.p.y(), -0.05 - 0.8 * 0.5 * a / 9.81, 1e-12);
    EXPECT_EQ(z.p.z(), h);
  }
}

TEST(MracFilter, RaisedGroundGivesTheSameMotion) {
  const Robot& r = asimo();
  const FilterOptions o;
  const double lift = 0.4;
  const auto a = runFilter(r, o, syntheticReference(r, 4.0, 1.0, o.dt));
  const auto b = runFilter(r, o, syntheticReference(r, 4.0, 1.0, o.dt, 0.0, lift));
  ASSERT_EQ(a.size(), b.size());
  double zmp = 0, delta = 0, foot = 0, force = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    zmp = std::max(zmp, (b[k].zmp_output.p - a[k].zmp_output.p - Vec3(0, 0, lift)).norm());
    delta = std::max(delta, (b[k].delta - a[k].delta).norm());
    for (int s = 0; s < 2; ++s) {
      if (a[k].distribution.foot[s].eta == 0.0 && b[k].distribution.foot[s].eta == 0.0)
        continue;  // an unloaded foot has no ZMP
      foot = std::max(foot, (b[k].distribution.foot[s].zmp - a[k].distribution.foot[s].zmp - Vec3(0, 0, lift)).norm());
      force = std::max(force, (b[k].distribution.foot[s].force - a[k].distribution.foot[s].force).norm());
    }
  }
  std::printf(
      "ground at z = %.1f m against z = 0: output ZMP differs by up to %.3g m, torso offset by %.3g m, foot "
      "ZMPs by %.3g m, foot forces by %.3g N\n",
      lift, zmp, delta, foot, force);
  EXPECT_LT(zmp, 1e-7);
  EXPECT_LT(delta, 1e-7);
  EXPECT_LT(foot, 1e-7);
  EXPECT_LT(force, 1e-5);
}

// ---- 8. The general distribution minimises the paper's Σ‖[n_x n_y]_A,k‖ (a sum of norms).

namespace {
// Σ_k ‖[n_x n_y]_A,k‖ of the η split with the given foot ZMPs (the plain norm, no smoothing).
double ankleTorqueNorms(const Vec6& f_net, const Vec3& p, const FootContact feet[2], const Vec3 zmp[2]) {
  Distribution d;
  splitByDistance(f_net, p, feet, zmp, d);
  return d.foot[0].ankle_moment.head<2>().norm() + d.foot[1].ankle_moment.head<2>().norm();
}

// Brute force over the feasible set: a line through p at angle θ, the right foot ZMP at p + s_R u,
// the left at p − s_L u (s ≥ 0), each inside its sole; coarse grid, then two finer grids around the best.
double gridMinimum(const Vec6& f_net, const Vec3& p, const FootContact feet[2], Vec3 best_zmp[2]) {
  double best = INFINITY, th0 = 0, sr0 = 0, sl0 = 0;
  double th_span = M_PI, s_span = 0.5;
  int n_th = 360, n_s = 120;
  std::vector<double> sr_ok, sl_ok;
  for (int level = 0; level < 4; ++level) {
    const double c_th = th0, c_r = sr0, c_l = sl0;
    for (int i = 0; i < n_th; ++i) {
      const double th = c_th + th_span * (2.0 * i / n_th - 1.0);
      const Vec3 u(std::cos(th), std::sin(th), 0.0);
      sr_ok.clear();
      sl_ok.clear();
      for (int a = 0; a <= n_s; ++a) {
        const double sr = level == 0 ? s_span * a / n_s : c_r + s_span * (2.0 * a / n_s - 1.0);
        const double sl = level == 0 ? s_span * a / n_s : c_l + s_span * (2.0 * a / n_s - 1.0);
        if (sr >= 0 && feet[0].sole_polygon.contains((p + sr * u).head<2>(), 0.0)) sr_ok.push_back(sr);
        if (sl >= 0 && feet[1].sole_polygon.contains((p - sl * u).head<2>(), 0.0)) sl_ok.push_back(sl);
      }
      for (const double sr : sr_ok)
        for (const double sl : sl_ok) {
          const Vec3 z[2] = {p + sr * u, p - sl * u};
          const double J = ankleTorqueNorms(f_net, p, feet, z);
          if (J < best) {
            best = J;
            th0 = th, sr0 = sr, sl0 = sl;
            best_zmp[0] = z[0], best_zmp[1] = z[1];
          }
        }
    }
    th_span *= 4.0 / n_th;
    s_span *= (level == 0 ? 2.0 : 4.0) / n_s;
    n_th = 40, n_s = 40;
  }
  return best;
}
}  // namespace

// Feet 20 cm apart fore/aft (the left one also turned 0.3 rad in the second case): net wrenches whose
// sum-of-squares split is not a minimiser of the paper's sum of norms (random draws where the two
// differed; in most draws the sum of norms is flat along a curve of splits and the even split of the
// squares is one of its minimisers).
TEST(ForceDistribution, IpoptMinimisesTheSumOfAnkleTorqueNorms) {
  struct Case {
    double left_yaw;
    Vec3 p, f;
    double n_z;
  };
  const Case cases[] = {{0.0, Vec3(0.028828819327875718, 0.039759340822810275, 0),
                         Vec3(-10.901048365855232, 38.355599826548456, 520), -0.82035793155040071},
                        {0.3, Vec3(0.034118514581275239, 0.035723636747879907, 0),
                         Vec3(18.315792943106572, 38.052575101887783, 520), -0.88495057940424404},
                        {0.3, Vec3(0.10382419388813972, -0.059054903171896475, 0),
                         Vec3(2.3199792676688968, -12.170079385776816, 520), -0.53119175262004259}};
  GeneralDistributor g{GeneralDistributor::Options()};
  for (const Case& c : cases) {
    FootContact feet[2];
    feetOf(asimo(), 0.20, feet);
    if (c.left_yaw != 0) {  // turn the left foot about its sole origin
      const Mat3 R = Eigen::AngleAxisd(c.left_yaw, Vec3::UnitZ()).toRotationMatrix();
      const Vec3 o = feet[kLeft].sole.p;
      feet[kLeft].ankle = Pose(R * feet[kLeft].ankle.R, o + R * (feet[kLeft].ankle.p - o));
      feet[kLeft].sole = Pose(R * feet[kLeft].sole.R, o);
      Vec2 v[8];
      int n = 0;
      for (const auto& cc : asimo().config.feet[kLeft].sole_polygon)
        v[n++] = feet[kLeft].sole.act(Vec3(cc.x(), cc.y(), 0)).head<2>();
      feet[kLeft].sole_polygon = ConvexPolygon::hull(v, n);
    }
    const Vec6 f_net = wrenchAtWorldOrigin(c.p, c.f, Vec3(0, 0, c.n_z));
    Distribution opt, grid;
    ASSERT_TRUE(g.solve(f_net, c.p, feet, opt));
    const Vec3 zo[2] = {opt.foot[0].zmp, opt.foot[1].zmp};
    Vec3 zg[2];
    const double J_ipopt = ankleTorqueNorms(f_net, c.p, feet, zo), J_grid = gridMinimum(f_net, c.p, feet, zg);
    splitByDistance(f_net, c.p, feet, zg, grid);
    std::printf(
        "p = (%.3f, %.3f), left foot turned %.1f rad: Ipopt %.4f N m (%.3f + %.3f), grid %.4f N m (%.3f + %.3f)\n",
        c.p.x(), c.p.y(), c.left_yaw, J_ipopt, opt.foot[0].ankle_moment.head<2>().norm(),
        opt.foot[1].ankle_moment.head<2>().norm(), J_grid, grid.foot[0].ankle_moment.head<2>().norm(),
        grid.foot[1].ankle_moment.head<2>().norm());
    // The grid's minimum bounds the true one from above; Ipopt's smoothed objective is within
    // 2 ε f_z = 0.01 N m of the plain norms.
    EXPECT_LE(J_ipopt, J_grid + 2e-3) << "Ipopt's split has a larger sum of ankle-torque norms than the grid's";
    EXPECT_GE(J_ipopt, J_grid - 0.02) << "the grid comes within 0.02 N m of the minimum";
    for (int s = 0; s < 2; ++s) EXPECT_TRUE(feet[s].sole_polygon.contains(opt.foot[s].zmp.head<2>(), 1e-7)) << s;
    EXPECT_LT(test::relErr(sumWrenches(opt), f_net), 1e-8);
  }
}

// --- The torso preview (filter/zmp_preview.hpp, beyond the paper) ---------------------------------

namespace {
// A box support [-0.1, 0.1] x [-0.15, 0.15] and a reference ZMP that leaves it along x by `e` for
// `duration` seconds from t0, inside the rest of the time.
std::vector<Vec2> excursion(int n, double dt, double t0, double duration, double e) {
  std::vector<Vec2> z(n, Vec2(0.02, 0.01));
  for (int k = 0; k < n; ++k)
    if (k * dt >= t0 && k * dt < t0 + duration) z[k] = Vec2(0.1 + e, 0.01);
  return z;
}
ConvexPolygon box() {
  const Vec2 v[4] = {{-0.1, -0.15}, {0.1, -0.15}, {0.1, 0.15}, {-0.1, 0.15}};
  return ConvexPolygon::hull(v, 4);
}
}  // namespace

// The plan solves its discrete pendulum equation exactly, so the pendulum's ZMP with the planned CoM
// offset lands on the target (the support shrunk by the preview margin) during the excursion and on
// the reference's elsewhere; and it is the continuous bounded solution of c − T² c̈ = d to O(Δt²):
// for a rectangular d of height e and length D centred at t_m, c = e (1 − e^{−D/2T} cosh((t − t_m)/T))
// inside and e sinh(D/2T) e^{−|t − t_m|/T} outside. It starts ahead of the excursion and never exceeds it.
TEST(TorsoPreview, SolvesThePendulumAndMatchesItsBoundedSolution) {
  const Robot& r = asimo();
  const double dt = 0.001, t0 = 2.0, D = 0.6, e = 0.05;
  const int n = 6000;
  const std::vector<Vec2> z = excursion(n, dt, t0, D, e);
  const std::vector<char> sup(n, 1);
  ZmpPreviewOptions po;
  po.margin = 0.01;
  const TorsoPreview p = planTorsoPreview(r, z, sup, box(), 0.0, dt, po);
  ASSERT_EQ(p.p.size(), static_cast<size_t>(n));
  EXPECT_EQ(p.steps_corrected, static_cast<int>(std::lround(D / dt)));
  EXPECT_NEAR(p.max_correction, e + po.margin, 1e-12);
  EXPECT_GT(p.rho, 0.5);
  EXPECT_LT(p.rho, 1.0);  // the legs take part of the torso's motion
  const double T2 = p.com_height / po.gravity, T = std::sqrt(T2);
  EXPECT_GT(p.com_height, 0.4);  // ASIMO's CoM
  const ConvexPolygon target = box().shrunk(po.margin);
  double worst_zmp = 0, worst_ref = 0;
  for (int k = 0; k < n; ++k) {
    const Vec2 c = p.rho * p.p[k].head<2>(), ca = p.rho * p.a[k].head<2>();
    const Vec2 zmp = z[k] + c - T2 * ca;  // the pendulum's ZMP with the offset
    const Vec2 want = target.signedDistance(z[k]) > 0 ? target.project(z[k]) : z[k];
    worst_zmp = std::max(worst_zmp, (zmp - want).norm());
    // Against the continuous solution (x only; y is not corrected).
    const double t = k * dt + 0.5 * dt, tm = t0 + 0.5 * D, d = -(e + po.margin);  // inwards: −x
    const double exact = std::abs(t - tm) < 0.5 * D ? d * (1 - std::exp(-D / (2 * T)) * std::cosh((t - tm) / T))
                                                    : d * std::sinh(D / (2 * T)) * std::exp(-std::abs(t - tm) / T);
    worst_ref = std::max(worst_ref, std::abs(c.x() - exact));
    EXPECT_NEAR(p.p[k].y(), 0.0, 1e-15);
    EXPECT_LE(c.norm(), std::abs(d) + 1e-12);
  }
  std::printf("T = %.3f s, rho = %.3f: pendulum ZMP on the target to %.2e m; continuous solution to %.2e m\n", T, p.rho,
              worst_zmp, worst_ref);
  EXPECT_LT(worst_zmp, 1e-9);
  EXPECT_LT(worst_ref, 5e-5);  // the sampled rectangle and the discrete second difference: O(Δt)
  // Ahead: a T before the excursion the torso is already moving (inwards, −x), by about e^{−1} of its
  // offset when the excursion starts.
  const int k_before = static_cast<int>((t0 - T) / dt), k_start = static_cast<int>(t0 / dt);
  EXPECT_LT(p.p[k_start].x(), -0.01);
  EXPECT_NEAR(p.p[k_before].x() / p.p[k_start].x(), std::exp(-1.0), 0.01);
  EXPECT_LT(p.v[k_before].x(), 0.0);
  // Far from it (2 s, 7 T, before), almost nothing.
  EXPECT_LT(std::abs(p.p[100].x()), 1e-3 * p.max_offset);
  // Inside everywhere, or in flight: no preview at all.
  const TorsoPreview none = planTorsoPreview(r, std::vector<Vec2>(n, Vec2(0.02, 0.01)), sup, box(), 0.0, dt, po);
  EXPECT_EQ(none.steps_corrected, 0);
  EXPECT_EQ(none.max_offset, 0.0);
  const TorsoPreview flight = planTorsoPreview(r, z, std::vector<char>(n, 0), box(), 0.0, dt, po);
  EXPECT_EQ(flight.max_offset, 0.0);
  EXPECT_THROW(planTorsoPreview(r, z, std::vector<char>(3, 1), box(), 0.0, dt, po), std::invalid_argument);
  EXPECT_THROW(planTorsoPreview(r, z, sup, box(), 0.0, 0.0, po), std::invalid_argument);
}

// The plan from per-step corrections (stepping: each step on its own support). A reference ZMP held at
// the middle while the support switches from one sole's box to another's, 0.3 m ahead (a step), then
// back: zmpCorrection against each step's support, then the plan, puts the pendulum's ZMP on each
// step's own target; the torso starts moving towards the new support about T before the switch. The
// per-step plan with one support throughout is the fixed-support plan to the bit.
TEST(TorsoPreview, PerStepSupportsPutThePendulumsZmpInEachStepsSupport) {
  const Robot& r = asimo();
  const double dt = 0.005;
  const int n = 1200, k1 = 400, k2 = 800;  // the second support from 2 s to 4 s
  const Vec2 shift(0.3, 0.0);
  std::vector<Vec2> z(n, Vec2(0.15, 0.0));
  ZmpPreviewOptions po;
  const ConvexPolygon a = box().shrunk(po.margin);
  Vec2 v[4];
  for (int i = 0; i < 4; ++i) v[i] = box().vertex(i) + shift;
  const ConvexPolygon b = ConvexPolygon::hull(v, 4).shrunk(po.margin);
  auto target = [&](int k) -> const ConvexPolygon& { return k >= k1 && k < k2 ? b : a; };
  std::vector<Vec2> d(n);
  for (int k = 0; k < n; ++k) d[k] = zmpCorrection(target(k), z[k], true);
  EXPECT_NEAR(d[0].x(), -0.06, 1e-12);  // onto the first box's front edge (0.1 − 0.01 margin)
  EXPECT_NEAR(d[k1].x(), 0.06, 1e-12);  // onto the second box's back edge (0.2 + 0.01)
  EXPECT_EQ(zmpCorrection(a, z[0], false), Vec2::Zero());  // in flight: none
  const TorsoPreview p = planTorsoPreview(r, d, 0.0, dt, po);
  const double T2 = p.com_height / po.gravity, T = std::sqrt(T2);
  double worst = 0;
  for (int k = 0; k < n; ++k) {
    const Vec2 zmp = z[k] + p.rho * (p.p[k].head<2>() - T2 * p.a[k].head<2>());
    worst = std::max(worst, target(k).signedDistance(zmp));
  }
  std::printf("per-step supports: the pendulum's ZMP inside each step's target to %.2e m (offset up to %.1f cm)\n",
              worst, 100 * p.max_offset);
  EXPECT_LT(worst, 1e-9);
  const int ahead = k1 - static_cast<int>(T / dt);
  EXPECT_GT(p.v[ahead].x(), 0.0);  // moving towards the second support before it is the support
  const TorsoPreview fixed = planTorsoPreview(r, z, std::vector<char>(n, 1), box(), 0.0, dt, po);
  for (int k = 0; k < n; ++k) d[k] = zmpCorrection(a, z[k], true);
  const TorsoPreview same = planTorsoPreview(r, d, 0.0, dt, po);
  for (int k = 0; k < n; ++k) ASSERT_EQ(same.p[k], fixed.p[k]) << k;
}

// ρ, the CoM's displacement per torso displacement with the soles fixed, by finite differences of the
// double-support solve, against the linearisation from the CoM Jacobian and the legs' rate matrix
// (q̇_legs = L v_B): ∂c/∂p_B = J_c,base + J_c,legs L, its linear-velocity columns.
TEST(TorsoPreview, ComPerTorsoDisplacementMatchesTheLinearisation) {
  const Robot& r = asimo();
  const Model& m = r.model;
  Data d(m);
  const Mat3X& Jc = comJacobian(m, d, r.standing_q);
  ik::DoubleSupport ds(r, r.standing_q);
  int nl = 0;
  for (int s = 0; s < 2; ++s) nl += static_cast<int>(r.feet[s].leg_joints.size());
  MatX L(nl, 6);
  ds.legRateMatrix(r.standing_q, L);
  Mat3X dc = Jc.leftCols<6>();
  int row = 0;
  for (int s = 0; s < 2; ++s)
    for (int j : r.feet[s].leg_joints) dc += Jc.col(m.jointV(j)) * L.row(row++);
  const Mat3 R = basePose(r.standing_q).R;  // body-frame linear velocity → world
  const Mat3 dc_dp = dc.block<3, 3>(0, 3) * R.transpose();
  const double lin = 0.5 * (dc_dp(0, 0) + dc_dp(1, 1));
  const double rho = comPerTorsoDisplacement(r);
  std::printf("rho: %.6f by finite differences, %.6f linearised\n", rho, lin);
  EXPECT_NEAR(rho, lin, 1e-4);
}

// On the fast synthetic motion the filter alone loses balance at speed 1.2; with the preview (auto) the
// clip is balanced, the report says so and when the filter alone lost it, every output ZMP is inside
// the support, and Δ (recorded) includes the preview.
TEST(TorsoPreview, AutoBalancesWhatTheFilterAloneLoses) {
  const Robot& r = asimo();
  FilterOptions o;
  const auto ref = syntheticReference(r, 6.0, 1.2, o.dt);
  PipelineOptions off;
  off.preview = PreviewMode::Off;
  ClipOutput a;
  filterTrajectory(r, trajectoryOf(ref, 1.0 / o.dt), off, a);
  ASSERT_TRUE(a.report.lost) << "the motion must defeat the filter alone for this test to mean anything";
  EXPECT_FALSE(a.report.preview_used);
  PipelineOptions on;
  ClipOutput b;
  filterTrajectory(r, trajectoryOf(ref, 1.0 / o.dt), on, b);
  std::printf("filter alone lost at %.3f s (%s); with the preview: %s, torso moved %.2f cm (preview %.2f cm)\n",
              a.report.lost_at, a.report.lost_reason.c_str(), verdictName(b.report.verdict),
              100 * b.report.max_torso_shift, 100 * b.report.preview_max_offset);
  EXPECT_FALSE(b.report.lost);
  EXPECT_TRUE(b.report.preview_used);
  EXPECT_EQ(b.report.preview_mode, "auto");
  EXPECT_DOUBLE_EQ(b.report.preview_lost_without_at, a.report.lost_at);
  EXPECT_EQ(b.report.preview_lost_without_reason, a.report.lost_reason);
  ASSERT_FALSE(b.report.reasons.empty());
  EXPECT_EQ(b.report.reasons.back().rfind("balanced with the torso preview", 0), 0u) << b.report.reasons.back();
  EXPECT_EQ(b.report.output_time_outside, 0.0);
  EXPECT_GE(b.report.max_torso_shift, b.report.preview_max_offset - 1e-3);
  EXPECT_EQ(b.result.steps(), static_cast<int>(ref.size()));
  // Off keeps the paper's filter: the same lost report as before the preview existed.
  EXPECT_EQ(a.report.preview_mode, "off");
}

// A motion the preview does not save either (auto): the first run's record, released while the second
// run was made (issue 18: two records of a long clip at once otherwise), is made again: the output is
// the filter alone's to the bit (every table, the polygons, the report but for its preview mode).
TEST(TorsoPreview, AutoKeepsTheFilterAlonesOutputToTheBitWhenThePreviewLosesToo) {
  const Robot& r = asimo();
  FilterOptions o;
  for (double speed : {2.0, 2.5, 3.0, 4.0}) {
    const auto ref = syntheticReference(r, 6.0, speed, o.dt);
    PipelineOptions off;
    off.preview = PreviewMode::Off;
    ClipOutput a, b;
    filterTrajectory(r, trajectoryOf(ref, 1.0 / o.dt), off, a);
    filterTrajectory(r, trajectoryOf(ref, 1.0 / o.dt), PipelineOptions(), b);
    if (!b.report.lost) continue;
    ASSERT_TRUE(a.report.lost);
    std::printf("speed %.1f: lost at %.3f s alone, the preview lost too; %d steps kept\n", speed, a.report.lost_at,
                a.result.steps());
    std::vector<const Table*> ta, tb;
    a.result.forEachTable([&](const Table& t) { ta.push_back(&t); });
    b.result.forEachTable([&](const Table& t) { tb.push_back(&t); });
    ASSERT_EQ(ta.size(), tb.size());
    for (size_t k = 0; k < ta.size(); ++k) {
      ASSERT_EQ(ta[k]->cols, tb[k]->cols) << "table " << k;
      ASSERT_EQ(ta[k]->data.size(), tb[k]->data.size()) << "table " << k;
      EXPECT_EQ(std::memcmp(ta[k]->data.data(), tb[k]->data.data(), ta[k]->data.size() * sizeof(double)), 0)
          << "table " << k;
    }
    for (auto [pa, pb] : {std::pair{&a.result.support, &b.result.support},
                          std::pair{&a.result.support_shrunk, &b.result.support_shrunk}}) {
      const Table da = pa->dense(), db = pb->dense();
      ASSERT_EQ(da.data.size(), db.data.size());
      EXPECT_EQ(std::memcmp(da.data.data(), db.data.data(), da.data.size() * sizeof(double)), 0);
    }
    EXPECT_EQ(b.report.preview_mode, "auto");
    EXPECT_FALSE(b.report.preview_used);
    b.report.preview_mode = a.report.preview_mode;
    EXPECT_EQ(formats::reportJson(b.report, "synthetic", "asimo"), formats::reportJson(a.report, "synthetic", "asimo"));
    return;
  }
  FAIL() << "no speed of the synthetic motion defeats the preview too: the test means nothing";
}
