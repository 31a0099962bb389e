// The paper's speed study (§VII, Fig. 5) on real clips from the corpus: the same clip played 1.5x
// faster, at its speed, 1.5x slower and 10x slower through the whole pipeline on the bundled robot.
// The reference ZMP's time outside the support grows with speed; ten times slower it coincides with
// the ground projection of the CoM; the filtered ZMP is inside the support on every step of every speed.
#include <cmath>
#include <cstdio>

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
};

SpeedRow runAt(const Robot& robot, const SkeletonMotion& motion, double speed) {
  PipelineOptions o;
  o.speed = speed;
  const ClipOutput out = processMotion(robot, motion, o);
  SpeedRow r{speed, out.report.reference_time_outside, out.report.reference_max_excursion, out.report.output_min_margin, 0,
             out.report.verdict, out.report.lost};
  // Reference ZMP against the CoM projection of the reference motion.
  Data d(robot.model);
  for (int k = 0; k < out.trajectory.size(); k += 5) {
    const auto& tr = out.trajectory;
    const ZmpResult z = computedZmp(robot.model, d, tr.q[k], tr.v[k], tr.a[k]);
    const Vec3 c = centerOfMass(robot.model, d, tr.q[k]);
    r.max_zmp_com = std::max(r.max_zmp_com, (z.p.head<2>() - c.head<2>()).norm());
  }
  std::printf("[ speed    ] %-40s x%-6.3f reference outside %.3f s (max %.1f cm), ZMP-CoM max %.2f cm, filtered margin %.2f cm, %s\n",
              motion.source.substr(motion.source.rfind('/') + 1).c_str(), speed, r.time_outside, 100 * r.max_excursion,
              100 * r.max_zmp_com, 100 * r.min_margin, verdictName(r.verdict));
  return r;
}
}  // namespace

TEST(SpeedStudy, BandaiStandingClips) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  double outside_fastest = 0;
  for (const char* clip : {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-2_raise-up-both-hands_normal_001.bvh"}) {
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
