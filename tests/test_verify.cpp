// `mrac verify`: the filtered motion and the unfiltered reference replayed in MuJoCo with real
// contacts (docs/verify.md): what MuJoCo measures, not what our code computed.
#include <cmath>
#include <cstdio>

#include "mrac/filter/support_region.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"
#include "mrac/verify/step_check.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {

std::string simulationMjcf(const std::string& robot_dir) {
  const formats::RobotFiles files = formats::readRobotFiles(robot_dir);
  formats::MjcfOptions opt;
  opt.joint_limits = true;
  opt.floor = true;
  opt.soles = formats::mjcfSoles(files.config);
  return formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), opt);
}

struct Replays {
  ClipOutput out;
  verify::ReplayResult filtered, reference;
};

Replays runAndReplay(const Robot& robot, const std::string& mjcf, const std::string& clip, double speed) {
  Replays r;
  PipelineOptions o;
  o.speed = speed;
  r.out = processMotion(robot, formats::readClip(clip), o);
  const ClipResult& c = r.out.result;
  verify::ReplayOptions ro;
  r.filtered = verify::replay(robot, mjcf, {c.rate, &c.q, &c.v, &c.tau}, ro);
  r.reference = verify::replay(robot, mjcf, {c.rate, &c.reference_q, &c.reference_v, &c.reference_tau}, ro);
  const auto af = verify::copAgreement(r.filtered.series, c.zmp_output);
  const auto ar = verify::copAgreement(r.reference.series, c.zmp_reference);
  for (const auto* p : {&r.filtered, &r.reference}) {
    std::printf(
        "[ verify   ] %-45s x%.3f %-9s %-7s steps %d/%d slip %.2f/%.2f cm notflat %.2f/%.2f s base err %.3f track %.3f "
        "torque %.2f (%.2f s) %.2fs wall\n",
        clip.substr(clip.rfind('/') + 1).c_str(), speed, p == &r.filtered ? "filtered" : "reference",
        verify::replayVerdictName(p->verdict), p->steps, p->trajectory_steps, 100 * p->max_slip[0],
        100 * p->max_slip[1], p->not_flat_time[0], p->not_flat_time[1], p->max_base_error, p->max_tracking_error,
        p->max_torque_use, p->saturated_time, p->wall_seconds);
    for (const auto& s : p->reasons) std::printf("              %s\n", s.c_str());
  }
  std::printf(
      "              CoP vs ZMP: filtered median %.2f p95 %.2f max %.2f cm; reference median %.2f p95 %.2f cm\n",
      100 * af.median, 100 * af.p95, 100 * af.max, 100 * ar.median, 100 * ar.p95);
  return r;
}

// Simulated CoP vs our filtered ZMP (horizontal distance over all steps in contact) on the standing
// clips at their own speed: measured medians 0.00-0.07 cm, 95th percentiles 0.05-0.30 cm
// (docs/verify.md). The bounds leave room for another MuJoCo build, not for a wrong model.
constexpr double kCopMedian = 0.003, kCopP95 = 0.01;

// The largest signed distance of the simulated CoP to the support polygon of its step (< 0 inside).
double worstCopOutsideSupport(const verify::ReplaySeries& S, const ClipResult& c) {
  double worst = -INFINITY;
  for (int k = 0; k < S.time.rows(); ++k) {
    Vec2 pts[kMaxSupportVertices];
    const int n = static_cast<int>(c.support_count(k, 0));
    for (int i = 0; i < n; ++i) pts[i] = Vec2(c.support(k, 2 * i), c.support(k, 2 * i + 1));
    const ConvexPolygon poly = ConvexPolygon::hull(pts, n);
    worst = std::max(worst, poly.signedDistance(Vec2(S.cop(k, 0), S.cop(k, 1))));
  }
  return worst;
}

void expectStandsFlat(const verify::ReplayResult& r, const std::string& what) {
  EXPECT_EQ(r.verdict, verify::ReplayVerdict::Stands) << what;
  EXPECT_EQ(r.steps, r.trajectory_steps) << what;
  for (int s = 0; s < 2; ++s) {
    EXPECT_LT(r.max_slip[s], 0.01) << what;
    EXPECT_LT(r.not_flat_time[s], 0.05) << what;
  }
}

}  // namespace

// The bundled clip: both replays stand, the feet flat, and MuJoCo's CoP follows our ZMP.
TEST(Verify, DemoClipStandsAndTheCopFollowsTheZmp) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const Replays r = runAndReplay(robot, mjcf, MRAC_DATA_DIR "/demo_reach_wave.bvh", 1.0);
  expectStandsFlat(r.filtered, "filtered");
  expectStandsFlat(r.reference, "reference");
  const auto a = verify::copAgreement(r.filtered.series, r.out.result.zmp_output);
  EXPECT_EQ(a.samples, r.out.result.steps());
  EXPECT_LT(a.median, kCopMedian);
  EXPECT_LT(a.p95, kCopP95);
  EXPECT_LT(worstCopOutsideSupport(r.filtered.series, r.out.result), 1e-3);
  // The contact forces carry the robot: mean normal force = weight within 1 %.
  double fz = 0;
  const auto& S = r.filtered.series;
  for (int k = 0; k < S.time.rows(); ++k) fz += S.foot_force[0](k, 2) + S.foot_force[1](k, 2);
  const double weight = robot.model.total_mass * 9.81;
  EXPECT_NEAR(fz / S.time.rows(), weight, 0.01 * weight);
}

// The paper's standing clips at their own speed: the filtered replay stands with the feet flat, the
// CoP inside the support, slip under 1 cm, and the CoP agrees with the filtered ZMP.
TEST(Verify, StandingCorpusClipsStand) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  for (const char* clip : {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-2_raise-up-both-hands_normal_001.bvh",
                           "dataset-1_bow_normal_001.bvh"}) {
    const Replays r = runAndReplay(robot, mjcf, corpus + "/mocap/bandai/" + clip, 1.0);
    expectStandsFlat(r.filtered, clip);
    EXPECT_LT(worstCopOutsideSupport(r.filtered.series, r.out.result), 1e-3) << clip;
    const auto a = verify::copAgreement(r.filtered.series, r.out.result.zmp_output);
    EXPECT_LT(a.median, kCopMedian) << clip;
    EXPECT_LT(a.p95, kCopP95) << clip;
  }
}

// Faster than recorded the clips can tip or slide even filtered: the verdict comes with its reasons,
// and the simulation runs to the end or to the fall (nothing silently dropped).
TEST(Verify, FasterClipsAreJudgedWithReasons) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  for (const char* clip : {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-1_bow_normal_001.bvh"}) {
    const Replays r = runAndReplay(robot, mjcf, corpus + "/mocap/bandai/" + clip, 1.5);
    for (const auto* p : {&r.filtered, &r.reference}) {
      ASSERT_FALSE(p->reasons.empty()) << clip;
      if (p->verdict != verify::ReplayVerdict::Falls) EXPECT_EQ(p->steps, p->trajectory_steps) << clip;
      if (p->verdict == verify::ReplayVerdict::Tips) EXPECT_GE(p->tip_time, 0.0) << clip;
      if (p->verdict == verify::ReplayVerdict::Slides) EXPECT_GE(p->slide_time, 0.0) << clip;
    }
  }
}

// The verdicts can fail: without feed-forward and with a limp PD the robot falls, and says when.
TEST(Verify, ALimpRobotFalls) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const int T = 400;
  Table q(robot.model.nq), v(robot.model.nv), tau(robot.model.nv);
  for (int k = 0; k < T; ++k) {
    q.append(robot.standing_q);
    v.append(VecX::Zero(robot.model.nv));
    tau.append(VecX::Zero(robot.model.nv));
  }
  verify::ReplayOptions o;
  o.pd_bandwidth = o.pd_leg_bandwidth = 0.05;
  const verify::ReplayResult r = verify::replay(robot, mjcf, {200.0, &q, &v, &tau}, o);
  EXPECT_EQ(r.verdict, verify::ReplayVerdict::Falls);
  EXPECT_GT(r.fall_time, 0.0);
  EXPECT_LT(r.steps, T);
  ASSERT_FALSE(r.reasons.empty());
  EXPECT_NE(r.reasons.front().find("falls at t ="), std::string::npos) << r.reasons.front();
  // A model without the floor or the soles is refused with what is missing.
  const formats::RobotFiles files = formats::readRobotFiles(MRAC_MODELS_DIR "/asimo");
  const std::string bare = formats::writeMjcf(formats::configuredDescription(files.urdf, files.config));
  try {
    verify::replay(robot, bare, {200.0, &q, &v, &tau}, o);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("floor"), std::string::npos) << e.what();
  }
}

// ---- Closed loop: the MRAC filter drives a torque-controlled MuJoCo robot, the measured state fed
// back every control step (lib/mrac/verify/closed_loop.hpp, docs/verify.md).
namespace {

struct ClosedLoopRun {
  ClipOutput out;
  verify::ClosedLoopResult loop;
};

// The clip through the pipeline, then its recorded reference (reference/q, v, a: what the .h5 holds)
// in closed loop at the default control rate.
ClosedLoopRun runClosedLoop(const Robot& robot, const std::string& mjcf, const std::string& clip, double speed,
                            int max_modification_iterations = FilterOptions().max_modification_iterations,
                            bool stop_before_loss = true) {
  ClosedLoopRun r;
  PipelineOptions po;
  po.speed = speed;
  po.stop_before_loss = stop_before_loss;
  r.out = processMotion(robot, formats::readClip(clip), po);
  const ClipResult& c = r.out.result;
  EXPECT_EQ(c.reference_a.rows(), c.steps());
  verify::ClosedLoopOptions o;
  o.filter = po.filter;
  o.filter.max_modification_iterations = max_modification_iterations;
  r.loop = verify::closedLoopReplay(robot, mjcf, {c.rate, &c.reference_q, &c.reference_v, &c.reference_a}, o);
  const verify::ReplayResult& p = r.loop.replay;
  const auto& a = r.loop.output_agreement;
  const auto& ar = r.loop.reference_agreement;
  std::printf(
      "[ closed   ] %-45s x%.3f %s%-7s steps %d/%d slip %.3f/%.3f cm lift %.2f/%.2f mm ub track %.4f rad "
      "torso %.3f cm modified %.2f s torque %.2f; CoP vs output ZMP median %.4f p95 %.4f max %.3f cm, vs reference "
      "median %.3f p95 %.3f cm; %.2fs wall\n",
      clip.substr(clip.rfind('/') + 1).c_str(), speed, max_modification_iterations ? "" : "unmodified ",
      verify::replayVerdictName(p.verdict), p.steps, p.trajectory_steps, 100 * p.max_slip[0], 100 * p.max_slip[1],
      1000 * p.max_lift[0], 1000 * p.max_lift[1], p.max_tracking_error, 100 * r.loop.max_torso_error,
      r.loop.modified_time, p.max_torque_use, 100 * a.median, 100 * a.p95, 100 * a.max, 100 * ar.median, 100 * ar.p95,
      p.wall_seconds);
  for (const auto& s : p.reasons) std::printf("              %s\n", s.c_str());
  return r;
}

// Measured CoP vs the filter's output ZMP in closed loop at 1 kHz, standing clips at their own speed:
// medians 0.000-0.003 cm, 95th percentiles 0.003-0.014 cm (docs/verify.md). Bounds with room for
// another MuJoCo build, not for a model or a loop that is wrong (200 Hz already gives 0.02-0.11 cm p95).
constexpr double kLoopCopMedian = 2e-4, kLoopCopP95 = 1e-3;

double worstCopOutsideFirstSupport(const verify::ReplaySeries& S, const ClipResult& c) {
  Vec2 pts[kMaxSupportVertices];
  const int n = static_cast<int>(c.support_count(0, 0));
  for (int i = 0; i < n; ++i) pts[i] = Vec2(c.support(0, 2 * i), c.support(0, 2 * i + 1));
  const ConvexPolygon poly = ConvexPolygon::hull(pts, n);  // the feet do not move
  double worst = -INFINITY;
  for (int k = 0; k < S.time.rows(); ++k) worst = std::max(worst, poly.signedDistance(Vec2(S.cop(k, 0), S.cop(k, 1))));
  return worst;
}

void expectStandsInClosedLoop(const ClosedLoopRun& r, const Robot& robot, const std::string& what) {
  const verify::ReplayResult& p = r.loop.replay;
  expectStandsFlat(p, what);
  EXPECT_FALSE(r.loop.filter_lost) << what;
  EXPECT_EQ(r.loop.control_rate, 1000.0) << what;
  EXPECT_EQ(r.loop.filter.zmp_output.rows(), p.series.time.rows()) << what;
  EXPECT_EQ(r.loop.output_agreement.samples, p.steps) << what;
  EXPECT_LT(r.loop.output_agreement.median, kLoopCopMedian) << what;
  EXPECT_LT(r.loop.output_agreement.p95, kLoopCopP95) << what;
  EXPECT_LT(worstCopOutsideFirstSupport(p.series, r.out.result), 1e-3) << what;
  EXPECT_LT(p.max_tracking_error, 0.02) << what;  // upper body to the reference [rad]
  double fz = 0;
  for (int k = 0; k < p.series.time.rows(); ++k) fz += p.series.foot_force[0](k, 2) + p.series.foot_force[1](k, 2);
  const double weight = robot.model.total_mass * 9.81;
  EXPECT_NEAR(fz / p.series.time.rows(), weight, 0.01 * weight) << what;
}

}  // namespace

// The bundled clip in closed loop: stands with the feet flat, and the CoP MuJoCo measures is the ZMP
// the filter commanded.
TEST(VerifyClosedLoop, DemoClipStandsAndTheCopIsTheFiltersZmp) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const ClosedLoopRun r = runClosedLoop(robot, mjcf, MRAC_DATA_DIR "/demo_reach_wave.bvh", 1.0);
  expectStandsInClosedLoop(r, robot, "demo");
  // One row per 1 ms control step of the clip's (T - 1) / 200 s.
  EXPECT_EQ(r.loop.replay.trajectory_steps, (r.out.result.steps() - 1) * 5 + 1);
  EXPECT_EQ(r.loop.substeps, 4);
}

// The paper's standing clips at their own speed stand in closed loop, CoP on the filter's ZMP.
TEST(VerifyClosedLoop, StandingCorpusClipsStand) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  for (const char* clip : {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-2_raise-up-both-hands_normal_001.bvh",
                           "dataset-1_bow_normal_001.bvh"})
    expectStandsInClosedLoop(runClosedLoop(robot, mjcf, corpus + "/mocap/bandai/" + clip, 1.0), robot, clip);
}

// The test that can fail: the demo at 2x leaves the support for a moment. Under MRAC the torque-
// controlled robot stands flat; the same loop with the modification switched off (the filter's
// RAC tracks the infeasible reference) tips a sole up by millimetres.
TEST(VerifyClosedLoop, WithoutTheModificationTheTorsoIsNotWhereTheFilterSaysItIs) {
  // The demo at 4x leaves the support for 0.2 s. With the modification the measured torso follows the
  // filter's modified motion (0.003 cm); without it the commanded wrench has its ZMP outside the soles,
  // the force distribution clamps the foot ZMPs to the soles (issue 11, fix 5), so the torques no longer
  // produce the commanded motion and the measured torso leaves it (0.06 cm, 20x). (Before the clamp,
  // the unmodified robot tipped: 7 mm corner lift at 2x.)
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const ClosedLoopRun filtered = runClosedLoop(robot, mjcf, MRAC_DATA_DIR "/demo_reach_wave.bvh", 4.0);
  EXPECT_EQ(filtered.loop.replay.verdict, verify::ReplayVerdict::Stands);
  EXPECT_GT(filtered.loop.modified_time, 0.0);  // the filter had to modify
  EXPECT_LT(std::max(filtered.loop.replay.max_lift[0], filtered.loop.replay.max_lift[1]), 1e-4);
  const ClosedLoopRun unmodified = runClosedLoop(robot, mjcf, MRAC_DATA_DIR "/demo_reach_wave.bvh", 4.0, 0);
  EXPECT_GT(unmodified.loop.max_torso_error, 5 * filtered.loop.max_torso_error);
  EXPECT_GT(std::max(unmodified.loop.replay.max_lift[0], unmodified.loop.replay.max_lift[1]),
            2 * std::max(filtered.loop.replay.max_lift[0], filtered.loop.replay.max_lift[1]));
}

// Beyond what standing can balance (the wave at 3x; the filter gives up at 2.67 s open loop) the
// closed loop stops where the filter gives up and says so.
TEST(VerifyClosedLoop, AFilterThatGivesUpEndsTheRunAsAFall) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  // The punch (the actor steps) as a whole-body motion, the library's default task mode: the filter loses
  // balance at 2.2 s (wave 3x was used until the per-component synchronisation balanced it).
  // The output as the filter left it (not brought to rest: PipelineOptions::stop_before_loss).
  const ClosedLoopRun r = runClosedLoop(robot, mjcf, corpus + "/mocap/bandai/dataset-1_punch_normal_001.bvh", 1.0,
                                        FilterOptions().max_modification_iterations, false);
  const verify::ReplayResult& p = r.loop.replay;
  EXPECT_EQ(p.verdict, verify::ReplayVerdict::Falls);
  EXPECT_TRUE(r.loop.filter_lost);
  EXPECT_NEAR(r.loop.lost_time, p.fall_time, 1e-12);
  EXPECT_LT(p.steps, p.trajectory_steps);
  ASSERT_FALSE(p.reasons.empty());
  EXPECT_NE(p.reasons.front().find("the filter gave up"), std::string::npos) << p.reasons.front();
}

// Tables that do not fit the robot are refused at the door.
TEST(VerifyClosedLoop, RefusesAReferenceThatDoesNotFit) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  Table q(robot.model.nq), v(robot.model.nv), a(robot.model.nv - 1);
  q.append(robot.standing_q);
  v.append(VecX::Zero(robot.model.nv));
  a.append(VecX::Zero(robot.model.nv - 1));
  EXPECT_THROW(verify::closedLoopReplay(robot, mjcf, {200.0, &q, &v, &a}, {}), std::invalid_argument);
  verify::ClosedLoopOptions o;
  o.control_rate = 0;
  EXPECT_THROW(verify::closedLoopReplay(robot, mjcf, {200.0, &q, &v, &v}, o), std::invalid_argument);
}

// --- The step check (verify/step_check.hpp): its decisions on scripted verdicts ---------------------

namespace {
// A replay whose verdict is a function of the step, counting its calls.
struct ScriptedReplay {
  std::function<mrac::verify::ReplayVerdict(double)> verdict_at;
  std::vector<double> asked;
  mrac::verify::ReplayResult operator()(double h) {
    asked.push_back(h);
    mrac::verify::ReplayResult r;
    r.verdict = verdict_at(h);
    r.options.timestep = h;
    r.reasons.push_back(std::string("simulated at ") + std::to_string(h));
    return r;
  }
};
}  // namespace

TEST(StepCheck, StandsIsNotRecheckedAndAFailureThatRepeatsIsKept) {
  using mrac::verify::ReplayVerdict;
  ScriptedReplay s{[](double) { return ReplayVerdict::Stands; }, {}};
  auto run = [&](double h) { return s(h); };
  mrac::verify::ReplayResult r = mrac::verify::replayWithStepCheck(run, 2.5e-4, 10, 2e7);
  EXPECT_EQ(s.asked.size(), 1u);
  EXPECT_EQ(r.verdict, ReplayVerdict::Stands);
  ASSERT_EQ(r.step_check.size(), 1u);
  EXPECT_TRUE(r.step_converged);

  ScriptedReplay t{[](double) { return ReplayVerdict::Tips; }, {}};
  auto run_t = [&](double h) { return t(h); };
  r = mrac::verify::replayWithStepCheck(run_t, 2.5e-4, 10, 2e7);
  EXPECT_EQ(t.asked, (std::vector<double>{2.5e-4, 1.25e-4}));
  EXPECT_EQ(r.verdict, ReplayVerdict::Tips);
  EXPECT_EQ(r.options.timestep, 2.5e-4);  // the coarse replay's series is kept
  EXPECT_TRUE(r.step_converged);
  EXPECT_NE(r.reasons.back().find("the same verdict at half the step"), std::string::npos) << r.reasons.back();
}

TEST(StepCheck, AVerdictOfTheCoarseStepIsReplacedByTheFinerStepsThatAgree) {
  using mrac::verify::ReplayVerdict;
  // The G1 case: slides at 0.25 ms, stands below.
  ScriptedReplay s{[](double h) { return h > 2e-4 ? ReplayVerdict::Slides : ReplayVerdict::Stands; }, {}};
  auto run = [&](double h) { return s(h); };
  mrac::verify::ReplayResult r = mrac::verify::replayWithStepCheck(run, 2.5e-4, 10, 2e7);
  EXPECT_EQ(s.asked, (std::vector<double>{2.5e-4, 1.25e-4, 6.25e-5}));
  EXPECT_EQ(r.verdict, ReplayVerdict::Stands);
  EXPECT_EQ(r.options.timestep, 1.25e-4);  // the replay at half the step, confirmed at a quarter
  EXPECT_TRUE(r.step_converged);
  ASSERT_EQ(r.step_check.size(), 3u);
  EXPECT_EQ(r.step_check[0].verdict, ReplayVerdict::Slides);
  EXPECT_NE(
      r.reasons.back().find("depends on the simulation step: slides at 0.25 ms, stands at 0.125 ms and 0.0625 ms"),
      std::string::npos)
      << r.reasons.back();
  EXPECT_EQ(r.reasons.front(), "simulated at " + std::to_string(1.25e-4));  // that replay's own sentences

  // Still changing at a quarter step: the finest is kept and marked.
  ScriptedReplay u{[](double h) {
                     return h > 2e-4 ? ReplayVerdict::Slides : h > 1e-4 ? ReplayVerdict::Tips : ReplayVerdict::Stands;
                   },
                   {}};
  auto run_u = [&](double h) { return u(h); };
  r = mrac::verify::replayWithStepCheck(run_u, 2.5e-4, 10, 2e7);
  EXPECT_EQ(r.verdict, ReplayVerdict::Stands);
  EXPECT_FALSE(r.step_converged);
  EXPECT_NE(r.reasons.back().find("did not converge"), std::string::npos) << r.reasons.back();
}

TEST(StepCheck, AFinerStepOverTheSimulationCeilingIsNotRun) {
  using mrac::verify::ReplayVerdict;
  ScriptedReplay s{[](double) { return ReplayVerdict::Falls; }, {}};
  auto run = [&](double h) { return s(h); };
  // 10 s at 0.25 ms is 40,000 steps; at half the step 80,000, over a ceiling of 50,000.
  const mrac::verify::ReplayResult r = mrac::verify::replayWithStepCheck(run, 2.5e-4, 10, 5e4);
  EXPECT_EQ(s.asked.size(), 1u);
  EXPECT_EQ(r.verdict, ReplayVerdict::Falls);
  EXPECT_FALSE(r.step_converged);
  EXPECT_NE(r.reasons.back().find("was not checked at a 0.125 ms step"), std::string::npos) << r.reasons.back();
}

// The case the step check is for, on the real robot: a Unitree G1 (35 kg) bowing at 1×. Its held feet
// creep on the contact springs at the default 0.25 ms step (9.7 mm measured), 2.2 mm at 0.125 ms and
// 0.16 mm at 0.0625 ms: a step artefact. With a 5 mm slip limit the coarse step "slides" and the finer
// ones stand; the check keeps the finer steps' verdict and says so. (At the default 1 cm limit every
// step stands, the coarse one by a few tenths of a millimetre.)
TEST(Verify, UnitreeG1BowSlidesOnlyAtTheCoarseStep) {
  MRAC_REQUIRE_CORPUS(corpus);
  const std::string urdf = corpus + "/robots/unitree_g1/g1_29dof.urdf";
  Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/g1", urdf);
  // The waist roll and pitch free in the IK, as before models/g1 locked them: this bow, so converted, is
  // the case whose creep is a step artefact (with them locked it stands at every step).
  robot.ik_locked.assign(robot.ik_locked.size(), 0);
  const formats::RobotFiles files = formats::readRobotFiles(MRAC_MODELS_DIR "/g1", urdf);
  formats::MjcfOptions mo;
  mo.joint_limits = mo.floor = true;
  mo.soles = formats::mjcfSoles(files.config);
  const std::string mjcf = formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), mo);
  const ClipOutput out =
      processMotion(robot, formats::readClip(corpus + "/mocap/bandai/dataset-1_bow_normal_001.bvh"), PipelineOptions());
  const ClipResult& c = out.result;
  ASSERT_NE(out.report.verdict, Verdict::Infeasible);
  std::vector<double> slip;
  auto at = [&](double h) {
    verify::ReplayOptions o;
    o.timestep = h;
    o.slip_limit = 0.005;
    verify::ReplayResult rr = verify::replay(robot, mjcf, {c.rate, &c.q, &c.v, &c.tau}, o);
    slip.push_back(std::max(rr.max_slip[0], rr.max_slip[1]));
    return rr;
  };
  const verify::ReplayResult r =
      verify::replayWithStepCheck(at, verify::ReplayOptions().timestep, c.steps() / c.rate + 1, 2e7);
  ASSERT_EQ(slip.size(), 3u);
  EXPECT_GT(slip[0], 10 * slip[2]) << "the creep at 0.25 ms is no longer a step artefact";
  ASSERT_EQ(r.step_check.size(), 3u);
  EXPECT_EQ(r.step_check[0].verdict, verify::ReplayVerdict::Slides)
      << "the coarse step no longer slides: update docs/verify.md";
  EXPECT_EQ(r.step_check[1].verdict, verify::ReplayVerdict::Stands);
  EXPECT_EQ(r.step_check[2].verdict, verify::ReplayVerdict::Stands);
  EXPECT_EQ(r.verdict, verify::ReplayVerdict::Stands);
  EXPECT_TRUE(r.step_converged);
  EXPECT_EQ(r.options.timestep, 0.5 * verify::ReplayOptions().timestep);
  std::printf("[ verify   ] G1 bow: slip %.2f / %.2f / %.2f mm; %s\n", 1e3 * slip[0], 1e3 * slip[1], 1e3 * slip[2],
              r.reasons.back().c_str());
}
