// The paper's speed study (§VII, Fig. 5) on real clips from the corpus: the same clip played 1.5x
// faster, at its speed, 1.5x slower and 10x slower through the whole pipeline on the bundled robot.
// The reference ZMP's time outside the support grows with speed; ten times slower it coincides with
// the ground projection of the CoM; the filtered ZMP is inside the support on every step of every speed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "mrac/com.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {
struct SpeedRow {
  double speed, time_outside, max_excursion, min_margin, max_zmp_com;
  Verdict verdict;
  bool lost;
  double torso_shift = 0, lost_at = 0, p95_zmp_com = 0;
  std::string lost_reason;
};

SpeedRow runAt(const Robot& robot, const SkeletonMotion& motion, double speed, TaskMode tasks = TaskMode::WholeBody,
               ModificationMode modification = ModificationMode::Exact) {
  PipelineOptions o;
  o.speed = speed;
  o.retarget.tasks = tasks;
  o.filter.modification = modification;
  o.preview = PreviewMode::Off;  // the paper's time-local filter (the preview would plan ahead of it)
  o.filter.friction = 0.0;  // nor the yaw limit (beyond the paper)
  const ClipOutput out = processMotion(robot, motion, o);
  SpeedRow r{speed,
             out.report.reference_time_outside,
             out.report.reference_max_excursion,
             out.report.output_min_margin,
             0,
             out.report.verdict,
             out.report.lost,
             0.0,
             0.0,
             0.0,
             std::string()};
  // Reference ZMP against the CoM projection of the reference motion.
  Data d(robot.model);
  std::vector<double> dist;
  const ClipResult& res = out.result;  // the reference the filter was given (processMotion moves it there)
  for (int k = 0; k < res.reference_q.rows(); k += 5) {
    const ZmpResult z = computedZmp(robot.model, d, res.reference_q[k], res.reference_v[k], res.reference_a[k]);
    const Vec3 c = centerOfMass(robot.model, d, res.reference_q[k]);
    dist.push_back((z.p.head<2>() - c.head<2>()).norm());
    r.max_zmp_com = std::max(r.max_zmp_com, dist.back());
  }
  std::sort(dist.begin(), dist.end());
  r.p95_zmp_com = dist.empty() ? 0.0 : dist[static_cast<size_t>(0.95 * (dist.size() - 1))];
  r.torso_shift = out.report.max_torso_shift;
  r.lost_at = out.report.lost_at;
  r.lost_reason = out.report.lost_reason;
  std::printf(
      "[ speed    ] %-40s x%-6.3f %-7s reference outside %.3f s (max %.1f cm), ZMP-CoM max %.2f cm (p95 %.2f), "
      "filtered margin %.2f cm, "
      "torso moved %.2f cm, %s%s%s\n",
      motion.source.substr(motion.source.rfind('/') + 1).c_str(), speed,
      modification == ModificationMode::Exact ? "exact" : "paper", r.time_outside, 100 * r.max_excursion,
      100 * r.max_zmp_com, 100 * r.p95_zmp_com, 100 * r.min_margin, 100 * r.torso_shift, verdictName(r.verdict),
      r.lost ? ": lost, " : "", r.lost ? r.lost_reason.c_str() : "");
  return r;
}
}  // namespace

TEST(SpeedStudy, BandaiStandingClips) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  double outside_fastest = 0;
  for (const char* clip :
       {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-2_raise-up-both-hands_normal_001.bvh"}) {
    const SkeletonMotion motion = formats::readClip(corpus + "/mocap/bandai/" + clip);
    std::vector<SpeedRow> rows;
    for (double s : {1.5, 1.0, 1.0 / 1.5, 0.1}) rows.push_back(runAt(robot, motion, s));
    // Faster is harder: the time outside does not decrease with speed, nor the ZMP-CoM distance.
    for (size_t k = 1; k < rows.size(); ++k) {
      EXPECT_LE(rows[k].time_outside, rows[k - 1].time_outside + 1e-9) << clip;
      EXPECT_LE(rows[k].max_zmp_com, rows[k - 1].max_zmp_com + 1e-9) << clip;
    }
    outside_fastest += rows[0].time_outside;
    EXPECT_EQ(rows[3].time_outside, 0.0) << clip;
    // Ten times slower, the dynamic effects vanish: ZMP = CoM projection (to 1 cm; 1.5x faster: far more).
    EXPECT_LT(rows[3].max_zmp_com, 0.01) << clip;
    EXPECT_GT(rows[0].max_zmp_com, 3 * rows[3].max_zmp_com) << clip;
    // With the filter, every speed is inside the support (shrunk by the margin) on every step.
    for (const auto& r : rows) {
      EXPECT_FALSE(r.lost) << clip << " x" << r.speed;
      EXPECT_GE(r.min_margin, 0.015 - 1e-6) << clip << " x" << r.speed;
      EXPECT_NE(r.verdict, Verdict::Infeasible) << clip << " x" << r.speed;
    }
  }
  // 1.5x faster leaves the support (with the default landmark pre-filter: raise both hands; the wave
  // stays 2 cm inside, docs/results.md).
  EXPECT_GT(outside_fastest, 0.0) << "1.5x faster should leave the support";
}

// The paper's experiment itself (§VII, docs/results.md): a long CMU clip (13_26, "direct traffic,
// wave", 25 s) in upper-body mode on the bundled robot. Measured: the reference leaves the support at
// 1x (1.27 s, 12.8 cm), longer and farther at 1.5x (3.39 s, 22 cm), 1/1.5x only 0.15 s by 3.4 cm,
// 1/10x not at all; with the exact modification 1x is balanced by a torso shift of 7.4 cm; the
// paper's one-step modification (eq. 27, articulated inertia) accumulates a torso rotation and is lost
// at 1x (rotation limit), as is 1.5x in both.
TEST(SpeedStudy, Cmu13_26UpperBodyThePapersExperiment) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const SkeletonMotion motion = formats::readClip(corpus + "/mocap/cmu-bvh/13_26.bvh");
  std::vector<SpeedRow> rows;
  for (double s : {1.5, 1.0, 1.0 / 1.5, 0.1}) rows.push_back(runAt(robot, motion, s, TaskMode::UpperBody));
  for (size_t k = 1; k < rows.size(); ++k) {  // faster is harder: longer and farther outside
    EXPECT_LT(rows[k].time_outside, rows[k - 1].time_outside);
    EXPECT_LT(rows[k].max_excursion, rows[k - 1].max_excursion);
    EXPECT_LT(rows[k].max_zmp_com, rows[k - 1].max_zmp_com);
  }
  EXPECT_GT(rows[1].time_outside, 0.5);  // infeasible at 1x without the filter, as in the paper
  EXPECT_GT(rows[1].max_excursion, 0.05);
  EXPECT_EQ(rows[3].time_outside, 0.0);  // ten times slower: inside, and on the CoM projection (95 % of
  EXPECT_LT(rows[3].p95_zmp_com, 0.01);  // the samples; single steps where an arm brakes at a joint
                                         // limit, at the IK's bounded acceleration whatever the speed,
                                         // reach 5.3 cm)
  EXPECT_GT(rows[0].p95_zmp_com, 3 * rows[3].p95_zmp_com);
  // 1x with the exact modification: balanced, every step inside the shrunk support, by centimetres.
  EXPECT_FALSE(rows[1].lost);
  EXPECT_EQ(rows[1].verdict, Verdict::FeasibleAfterFiltering);
  EXPECT_GE(rows[1].min_margin, 0.015 - 1e-6);
  EXPECT_GT(rows[1].torso_shift, 0.02);
  EXPECT_LT(rows[1].torso_shift, 0.15);
  EXPECT_FALSE(rows[2].lost);
  // The paper's modification at 1x: lost (documented in docs/results.md; the test notices a change).
  const SpeedRow paper = runAt(robot, motion, 1.0, TaskMode::UpperBody, ModificationMode::Paper);
  EXPECT_TRUE(paper.lost) << "the paper's modification now balances 13_26: update docs/results.md";
}
