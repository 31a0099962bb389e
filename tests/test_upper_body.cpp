// Upper-body mode (issue 11, docs/mocap.md "Task modes"): the paper's setting, feet planted side by
// side, the torso over them, the arms, chest and head relative to the actor's trunk.
//   - Invariance: an actor who walks and turns gives the same landmarks as the same actor standing
//     (the travel and the heading are removed exactly), the pelvis stays over the feet, never above
//     its standing height less the crouch; `auto` tells a stepping clip from a standing one.
//   - Every corpus clip, whole length, at 1× on ASIMO, H1 and TALOS: the outcome per clip is the
//     table below (balanced, or infeasible for a named joint's torque limit in the output or in the
//     reference itself, or an open case stated with its reason); every balanced ASIMO output replayed in MuJoCo (PD
//     replay) stands but two, stated below (tests/test_verify.cpp holds the replay's own checks).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/pipeline/process.hpp"
#include "test_util.hpp"
#if MRAC_TEST_WITH_MUJOCO
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/verify/replay.hpp"
#include "mrac/verify/step_check.hpp"
#endif

namespace mrac {
namespace {

const std::string kDemo = std::string(MRAC_DATA_DIR) + "/demo_reach_wave.bvh";

const Robot& asimo() {
  static const Robot r = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  return r;
}

/// The demo actor made to walk 1.2 m and turn by 1.5 rad over the clip (Y up: the ground is x–z),
/// rigidly: frame 0 is unchanged, so the normalisation is the same.
SkeletonMotion walkingCopy(const SkeletonMotion& m) {
  SkeletonMotion w = m;
  for (int f = 0; f < w.num_frames; ++f) {
    const double s = static_cast<double>(f) / (w.num_frames - 1);
    const Eigen::Quaterniond A(Eigen::AngleAxisd(1.5 * s, Vec3::UnitY()));
    w.rotation(f, 0) = A * w.rotation(f, 0);
    Vec3& t = w.translations[static_cast<size_t>(f) * static_cast<size_t>(w.num_tracks)];
    t = A * t + Vec3(0.9 * s, 0.0, -0.8 * s);
  }
  return w;
}

double worstDifference(const LandmarkMotion& a, const LandmarkMotion& b) {
  double worst = 0;
  for (size_t k = 0; k < a.frames.size(); ++k)
    for (int l = 0; l < kLandmarkCount; ++l)
      worst =
          std::max(worst, (a.frames[k].p[static_cast<size_t>(l)] - b.frames[k].p[static_cast<size_t>(l)]).norm() +
                              (a.frames[k].R[static_cast<size_t>(l)] - b.frames[k].R[static_cast<size_t>(l)]).norm());
  return worst;
}

TEST(UpperBody, TheActorsWalkAndTurnAreRemovedExactly) {
  const SkeletonMotion standing = formats::readBvhFile(kDemo);
  const SkeletonMotion walking = walkingCopy(standing);
  RetargetOptions ub;
  ub.tasks = TaskMode::UpperBody;
  const LandmarkMotion a = retarget(standing, asimo(), ub), b = retarget(walking, asimo(), ub);
  EXPECT_LT(worstDifference(a, b), 1e-9);
  // Whole-body mode follows the walk (the check above can fail).
  const LandmarkMotion c = retarget(walking, asimo());
  EXPECT_GT(worstDifference(a, c), 0.5);
  // The pelvis stays over the feet and never rises above standing − crouch (+ the 1 cm saturation).
  const RetargetModel M = makeRetargetModel(walking, asimo(), ub);
  const Vec3 P = M.robot_standing[static_cast<size_t>(Landmark::Pelvis)].p;
  double xy = 0, z_max = -1;
  for (const LandmarkFrame& f : b.frames) {
    xy = std::max(xy, (f.p[0] - P).head<2>().norm());
    z_max = std::max(z_max, f.p[0].z());
  }
  EXPECT_LT(xy, 1e-9);
  EXPECT_LE(z_max, P.z() - ub.upper_body_crouch + 0.01);
}

TEST(UpperBody, AutoChoosesUpperBodyWhenTheActorSteps) {
  const SkeletonMotion standing = formats::readBvhFile(kDemo);
  RetargetOptions o;
  o.tasks = TaskMode::Auto;
  const RetargetModel a = makeRetargetModel(standing, asimo(), o);
  EXPECT_EQ(a.tasks, TaskMode::WholeBody);
  EXPECT_LT(a.actor_foot_travel, 0.01);
  EXPECT_NE(a.tasks_reason.find("stands in place"), std::string::npos) << a.tasks_reason;
  const RetargetModel b = makeRetargetModel(walkingCopy(standing), asimo(), o);
  EXPECT_EQ(b.tasks, TaskMode::UpperBody);
  EXPECT_GT(b.actor_foot_travel, 0.5);  // the 1.2 m walk at robot scale (ASIMO: 0.86 m)
  EXPECT_NEAR(b.actor_turn, 1.5, 0.05);
  EXPECT_NE(b.tasks_reason.find("the actor steps"), std::string::npos) << b.tasks_reason;
  EXPECT_NE(b.tasks_reason.find("feet planted"), std::string::npos) << b.tasks_reason;
  // Recorded in the landmarks and the report.
  PipelineOptions po;
  po.retarget.tasks = TaskMode::Auto;
  const ClipOutput out = processMotion(asimo(), walkingCopy(standing), po);
  EXPECT_EQ(out.landmarks.tasks, TaskMode::UpperBody);
  EXPECT_EQ(out.report.tasks, "upper-body");
  EXPECT_EQ(out.report.tasks_requested, "auto");
  EXPECT_EQ(out.report.tasks_reason, b.tasks_reason);
}

// The hip that scales the legs is the hip pitch joint whatever the joint order: the Unitree G1's legs go
// pitch, roll, yaw, knee, and the joint before its knee (the hip yaw) is 12 cm down the thigh.
TEST(UpperBody, TheHipIsTheHipPitchWhateverTheJointOrder) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot g1 = formats::loadRobot("g1");
  const RetargetModel M = makeRetargetModel(formats::readBvhFile(kDemo), g1);
  Data d(g1.model);
  forwardKinematics(g1.model, d, g1.standing_q);
  const Vec3 pitch = d.oMi[static_cast<size_t>(g1.model.bodyOfJoint(g1.model.jointIndex("right_hip_pitch_joint")))].p;
  const Vec3 yaw = d.oMi[static_cast<size_t>(g1.model.bodyOfJoint(g1.model.jointIndex("right_hip_yaw_joint")))].p;
  const Vec3 hip = M.robot_standing[static_cast<size_t>(Landmark::RHip)].p;
  EXPECT_LT((hip - pitch).norm(), 1e-9) << hip.transpose() << " vs " << pitch.transpose();
  EXPECT_GT((pitch - yaw).norm(), 0.08);  // what the old rule took
  // ASIMO's order (yaw, roll, pitch, knee): the joint before the knee, as before.
  const RetargetModel A = makeRetargetModel(formats::readBvhFile(kDemo), asimo());
  Data da(asimo().model);
  forwardKinematics(asimo().model, da, asimo().standing_q);
  const Vec3 ap = da.oMi[static_cast<size_t>(asimo().model.bodyOfJoint(asimo().model.jointIndex("r_hip_pitch")))].p;
  EXPECT_LT((A.robot_standing[static_cast<size_t>(Landmark::RHip)].p - ap).norm(), 1e-9);
}

TEST(UpperBody, BadCrouchIsRefused) {
  RetargetOptions o;
  o.upper_body_crouch = -0.01;
  EXPECT_THROW(makeRetargetModel(formats::readBvhFile(kDemo), asimo(), o), MocapError);
}

TEST(UpperBody, TaskModeNames) {
  for (TaskMode m : {TaskMode::WholeBody, TaskMode::UpperBody, TaskMode::Auto}) {
    TaskMode back = TaskMode::Auto;
    ASSERT_TRUE(parseTaskMode(taskModeName(m), back));
    EXPECT_EQ(back, m);
  }
  TaskMode x = TaskMode::Auto;
  EXPECT_FALSE(parseTaskMode("upper_body", x));
}

// --- Every corpus clip ------------------------------------------------------------------------------

struct CorpusClip {
  const char* name;
  const char* file;
  const char* asf;  // AMC clips: the skeleton beside them
};

const CorpusClip kClips[] = {
    {"bow", "mocap/bandai/dataset-1_bow_normal_001.bvh", nullptr},
    {"punch", "mocap/bandai/dataset-1_punch_normal_001.bvh", nullptr},
    {"raise", "mocap/bandai/dataset-2_raise-up-both-hands_normal_001.bvh", nullptr},
    {"wave", "mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", nullptr},
    {"02_01", "mocap/cmu-bvh/02_01.bvh", nullptr},
    {"02_04", "mocap/cmu-bvh/02_04.bvh", nullptr},
    {"13_10", "mocap/cmu-bvh/13_10.bvh", nullptr},
    {"13_26", "mocap/cmu-bvh/13_26.bvh", nullptr},
    {"14_07", "mocap/cmu-bvh/14_07.bvh", nullptr},
    {"07_05", "mocap/cmu-asfamc/07_05-walk.amc", "mocap/cmu-asfamc/07-walk.asf"},
    {"131_04", "mocap/cmu-asfamc/131_04-dance.amc", "mocap/cmu-asfamc/131-dance.asf"},
};

// Expected outcome per robot, in kClips order: 'B' balanced (feasible as is or after filtering), 'T'
// infeasible only because joints need more than their URDF torque limit (named in the reasons, the
// filter kept balance over the whole clip), 'J' the filter loses balance and the reference itself, before
// any balancing, needs more than the torque limit of joints off the legs, which the filter (moving the
// torso only) cannot change: infeasible for named joint limits at this speed, 'L' open: the filter loses
// balance with the reference within the limits of the joints off the legs (reported with the reason,
// docs/results.md; none left since the yaw's own synchronisation, FilterOptions::yaw_sync_accel).
struct RobotCase {
  const char* name;
  const char* urdf;  // in the corpus, "" for the bundled robot
  const char* expected;
  const char* previewed;  // 'p' balanced with the torso preview where the filter alone lost balance or
                          // left a foot unloaded longer (FeasibilityReport::foot_unloaded_time: the
                          // position-controlled robot tips it), 'x' lost with and without it, '.' the
                          // filter alone
  // The PD replay in MuJoCo (the position-controlled robot, as `mrac run --verify` judges it: at 0.25 ms,
  // a failure checked at half the step) of each balanced output: 's' stands, 't' tips, 'l' slides, 'f'
  // falls, '.' not balanced (not replayed). Every balanced output stands with the yaw limit (the CLI's
  // default). Without it (MRAC_TEST_YAW_LIMIT=off, one run 2026-12-25) the outcomes are the same but
  // TALOS 13_26 and 131_04 torque-limited ('T': the filter keeps balance), the previews ASIMO
  // ".p....ppp.p", H1 ".....p.p..p", TALOS ".pppppppppp", G1 ".p...pppp.p", G1 23-DoF "...p.pppp.p",
  // and the replays ASIMO "ssssssstsst", H1 "s.sss....s.", TALOS "s...s....s.", G1 "sssss.stsst",
  // G1 23-DoF "ssssssstsst": 6 of 40 balanced outputs tip (docs/results.md).
  const char* replay;
};
const RobotCase kRobots[] = {
    {"asimo", "", "BBBBBBBBBBB", ".p....pp..p", "sssssssssss"},
    {"h1", "robots/unitree_h1/h1.urdf", "BTBBBTTTTBT", ".......p..p", "s.sss....s."},
    {"talos", "robots/pal_talos/talos_reduced.urdf", "BTTTBTTJTBJ", ".ppppppxp.p", "s...s....s."},
    // The 29-DoF G1 with its waist roll and pitch locked in the IK (models/g1: ik_locked_joints): with
    // them free the filter alone balanced 5 of the 11 ("BLBBBLLLLBL"), the IK swinging them
    // (docs/results.md); 02_04 needs 107 % of the (locked) waist pitch's torque limit. Without the torso
    // preview (the paper's filter alone) the tables were, with a 1.5 cm margin on every robot (before TALOS's
    // and the G1s' own, support_margin_fraction): H1 "BTBBBTTTTBL", TALOS "BJTTBTJJJBJ", G1
    // "BBBBBTJJLBB", G1 23-DoF "BBBBBLBLTBB" (the clips marked 'p').
    {"g1", "robots/unitree_g1/g1_29dof.urdf", "BBBBBTBBBBB", ".p...pppp.p", "sssss.sssss"},
    {"g1_23dof", "robots/unitree_g1/g1_23dof.urdf", "BBBBBBBBBBB", "..pp.pppp.p", "sssssssssss"},
};

bool yawStudy() {
  const char* e = std::getenv("MRAC_TEST_YAW_LIMIT");
  return e && std::string(e) == "off";
}

// A reason of a lost clip (after the loss and the stop) names the joints off the legs whose torque limit the reference
// exceeds; checked against the per-joint figures it is made from.
bool referenceBreaksJointLimits(const FeasibilityReport& r) {
  if (!r.lost) return false;
  bool over = false;
  for (const JointUse& u : r.joints) over |= !u.leg && u.reference_torque > 1;
  bool said = false;
  for (const std::string& s : r.reasons) said |= s.rfind("the reference itself, before any balancing", 0) == 0;
  EXPECT_EQ(over, said);
  return over && said;
}

bool onlyTorqueLimits(const FeasibilityReport& r) {
  if (r.lost || r.reasons.empty()) return false;
  for (const std::string& s : r.reasons)
    if (s.find("torque limit") == std::string::npos && s.rfind("balanced with the torso preview", 0) != 0) return false;
  return true;
}

void checkRobot(const RobotCase& rc, const std::string& corpus) {
  const Robot robot = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/" + rc.name,
                                         *rc.urdf ? corpus + "/" + rc.urdf : std::string());
#if MRAC_TEST_WITH_MUJOCO
  std::string mjcf;
  {  // the simulation model as `mrac run --verify` writes it
    const formats::RobotFiles files = formats::readRobotFiles(std::string(MRAC_MODELS_DIR) + "/" + rc.name,
                                                              *rc.urdf ? corpus + "/" + rc.urdf : std::string());
    formats::MjcfOptions mo;
    mo.joint_limits = mo.floor = true;
    mo.soles = formats::mjcfSoles(files.config);
    mjcf = formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), mo);
  }
#endif
  std::string got[3];
  for (size_t i = 0; i < std::size(kClips); ++i) {
    const CorpusClip& c = kClips[i];
    SCOPED_TRACE(std::string(rc.name) + " " + c.name);
    formats::ClipReadOptions ro;
    if (c.asf) ro.asf = corpus + "/" + c.asf;
    PipelineOptions po;
    po.retarget.tasks = TaskMode::UpperBody;
    po.filter.support_margin = robotSupportMargin(robot.config);  // as the CLI's default: the robot's
    // As the CLI's default `--yaw-limit on` (friction 0.7, docs/filter.md "The yaw moment");
    // MRAC_TEST_YAW_LIMIT=off: the same study without it, its tables printed, not checked.
    po.filter.friction = yawStudy() ? 0.0 : 0.7;
    const ClipOutput out = processMotion(robot, formats::readClip(corpus + "/" + c.file, ro), po);
    const FeasibilityReport& r = out.report;
    const char outcome = r.verdict != Verdict::Infeasible ? 'B'
                         : onlyTorqueLimits(r)            ? 'T'
                         : referenceBreaksJointLimits(r)  ? 'J'
                                                          : 'L';
    // The torso preview (auto): used when the filter alone lost balance, kept when it then balances.
    const char previewed = r.preview_used ? 'p' : r.preview_lost_without_at >= 0 || r.lost ? 'x' : '.';
    got[0] += outcome;
    got[1] += previewed;
    std::printf(
        "[ upper    ] %-6s %-7s %-24s %c%c (expected %c%c) ref outside %.2f s up to %.1f cm, torso moved %.1f cm "
        "(preview %.1f cm; without it lost at %.2f s, a foot unloaded %.3f s; with it %.3f s), sync %.2f s | %s\n",
        rc.name, c.name, verdictName(r.verdict), outcome, previewed, rc.expected[i], rc.previewed[i],
        r.reference_time_outside, 100 * r.reference_max_excursion, 100 * r.max_torso_shift, 100 * r.preview_max_offset,
        r.preview_lost_without_at, r.preview_unloaded_without, r.foot_unloaded_time, r.longest_synchronisation,
        r.reasons.empty() ? "" : r.reasons.front().c_str());
    if (!yawStudy()) {
      EXPECT_EQ(outcome, rc.expected[i]) << (r.reasons.empty() ? "" : r.reasons.front());
      EXPECT_EQ(previewed, rc.previewed[i]) << (r.reasons.empty() ? "" : r.reasons.back());
    }
    if (previewed == 'p') {  // said, with when the filter alone lost or how long it left a foot unloaded
      EXPECT_TRUE(r.preview_lost_without_at >= 0 || r.preview_unloaded_without > r.foot_unloaded_time);
      if (outcome == 'B' || outcome == 'T')
        EXPECT_EQ(r.reasons.back().rfind("balanced with the torso preview", 0), 0u) << r.reasons.back();
      EXPECT_GT(r.preview_max_offset, 0.0);
      EXPECT_LT(r.preview_max_offset, FilterOptions().max_torso_offset);
    }
    EXPECT_EQ(r.tasks, "upper-body");
    // What `auto` decides from (docs/mocap.md): the Bandai standing clips move an ankle by under 1 cm,
    // every other corpus clip by more than the 8 cm threshold.
    const std::string n = c.name;
    if (n == "bow" || n == "raise" || n == "wave")
      EXPECT_LT(r.actor_foot_travel, 0.01);
    else
      EXPECT_GT(r.actor_foot_travel, RetargetOptions().foot_travel_threshold);
    EXPECT_TRUE(r.finite);
    if (outcome == 'B' || outcome == 'T') EXPECT_FALSE(r.lost);
#if MRAC_TEST_WITH_MUJOCO
    if (outcome == 'B') {
      const ClipResult& cr = out.result;
      // As `mrac run --verify` judges it: at the default step, and a verdict other than standing checked at
      // half (and a quarter of) the step (verify::replayWithStepCheck).
      const verify::ReplayOptions replay_options;
      const verify::ReplayResult rep = verify::replayWithStepCheck(
          [&](double h) {
            verify::ReplayOptions oh = replay_options;
            oh.timestep = h;
            return verify::replay(robot, mjcf, {cr.rate, &cr.q, &cr.v, &cr.tau}, oh);
          },
          replay_options.timestep, cr.steps() / cr.rate + replay_options.settle, 2e7);
      const char v = rep.verdict == verify::ReplayVerdict::Stands  ? 's'
                     : rep.verdict == verify::ReplayVerdict::Tips  ? 't'
                     : rep.verdict == verify::ReplayVerdict::Falls ? 'f'
                                                                   : 'l';  // slides
      got[2] += v;
      std::printf("[ upper    ]        MuJoCo replay: %s, %d/%d steps, slip %.2f/%.2f cm%s%s\n",
                  verify::replayVerdictName(rep.verdict), rep.steps, rep.trajectory_steps, 100 * rep.max_slip[0],
                  100 * rep.max_slip[1], rep.reasons.empty() ? "" : ": ",
                  rep.reasons.empty() ? "" : rep.reasons.back().c_str());
      if (!yawStudy()) EXPECT_EQ(v, rc.replay[i]) << (rep.reasons.empty() ? "" : rep.reasons.front());
    } else {
      got[2] += '.';
    }
#endif
    std::fflush(stdout);
  }
  std::printf("[ upper    ] %s: %s %s %s\n", rc.name, got[0].c_str(), got[1].c_str(), got[2].c_str());
}

TEST(UpperBodyCorpus, Asimo) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkRobot(kRobots[0], corpus);
}

TEST(UpperBodyCorpus, UnitreeH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkRobot(kRobots[1], corpus);
}

TEST(UpperBodyCorpus, Talos) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkRobot(kRobots[2], corpus);
}

TEST(UpperBodyCorpus, UnitreeG1) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkRobot(kRobots[3], corpus);
}

TEST(UpperBodyCorpus, UnitreeG1_23Dof) {
  MRAC_REQUIRE_CORPUS(corpus);
  checkRobot(kRobots[4], corpus);
}

// Froude timing (issue 12 item 5): the clip's frames played at speed / √s, s the retargeting's leg
// scale, so the clip's output duration is its recorded one times √s (the same frames, the same
// landmarks); with --speed on top, the two multiply. The report records both.
TEST(FroudeTiming, TheClipIsRetimedBySqrtOfTheLegScale) {
  const Robot robot = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  const SkeletonMotion motion = formats::readBvhFile(MRAC_DATA_DIR "/demo_reach_wave.bvh");
  PipelineOptions plain;
  const ClipOutput a = processMotion(robot, motion, plain);
  PipelineOptions froude;
  froude.froude_timing = true;
  froude.speed = 1.5;
  const ClipOutput b = processMotion(robot, motion, froude);
  const double s = b.report.leg_scale;
  std::printf("leg scale %.4f: clip %.4f s as recorded, %.4f s with Froude timing at 1.5x (playback %.4f)\n", s,
              a.report.clip_duration, b.report.clip_duration, b.report.playback_speed);
  EXPECT_GT(s, 0.3);
  EXPECT_LT(s, 1.0);  // ASIMO's legs are shorter than the actor's: the clip plays faster
  EXPECT_DOUBLE_EQ(a.report.leg_scale, s);
  EXPECT_FALSE(a.report.froude_timing);
  EXPECT_DOUBLE_EQ(a.report.playback_speed, 1.0);
  EXPECT_TRUE(b.report.froude_timing);
  EXPECT_DOUBLE_EQ(b.report.speed, 1.5);
  EXPECT_NEAR(b.report.playback_speed, 1.5 / std::sqrt(s), 1e-12);
  EXPECT_NEAR(b.report.clip_duration, a.report.clip_duration * std::sqrt(s) / 1.5, 1e-9);
  EXPECT_NEAR(b.landmarks.rate, a.landmarks.rate * 1.5 / std::sqrt(s), 1e-9);
  PipelineOptions bad = froude;
  EXPECT_THROW(playbackSpeed(bad, 0.0), std::invalid_argument);
  EXPECT_THROW(playbackSpeed(bad, NAN), std::invalid_argument);
  EXPECT_DOUBLE_EQ(playbackSpeed(plain, 0.25), 1.0);  // off: the leg scale plays no part
}

}  // namespace
}  // namespace mrac
