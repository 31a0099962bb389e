// Trajectories safe to send to a robot (issue 13): every output starts and ends at rest in the
// standing posture, the lead-in enters the clip at the clip's own velocity (no step in velocity where
// the clip begins), and a clip whose filter loses balance is brought to rest before the loss
// (PipelineOptions::stop_before_loss) instead of ending moving.
//   - LandmarkInterpolator with Ends: rest at t = 0, the clip's velocity at frame 0, the start frame
//     at the end, continuity at every junction (finite differences of the interpolator itself).
//   - solveIk: q at the end is the standing posture, v and a zero at both ends, the IK's bounds kept.
//   - processMotion on a corpus clip that loses balance: the stopped output equals the unstopped one
//     up to the cut (less the smoothing's reach), keeps its ZMP inside the support, ends at rest; the
//     report stays infeasible, with the loss time and usable_until.
#include <gtest/gtest.h>

#include <cmath>

#include "ik_synthetic.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/pipeline/process.hpp"
#include "test_util.hpp"

namespace mrac {
namespace {

const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

// A landmark motion moving at a constant velocity from its first frame to its last.
LandmarkMotion constantVelocity(const Robot& robot, const Vec3& v, double duration, double rate) {
  LandmarkMotion m;
  m.rate = rate;
  m.source = "constant velocity";
  const LandmarkFrame stand = ik::robotLandmarks(robot, robot.standing_q);
  const Vec3 offset(0.1, -0.05, 0.02);  // frame 0 is away from the standing landmarks
  for (int i = 0; i <= static_cast<int>(duration * rate); ++i) {
    LandmarkFrame f = stand;
    for (int l = 0; l < kLandmarkCount; ++l) f.p[l] += offset + v * (i / rate);
    m.frames.push_back(f);
  }
  return m;
}

Vec3 position(const ik::LandmarkInterpolator& in, double t, int l) {
  LandmarkFrame f;
  in.at(t, f);
  return f.p[l];
}
Vec3 velocity(const ik::LandmarkInterpolator& in, double t, int l, double h = 1e-5) {
  return (position(in, t + h, l) - position(in, t - h, l)) / (2 * h);
}

TEST(TrajectoryEnds, InterpolatorStartsAtRestEntersTheClipAtItsVelocityAndReturns) {
  const Robot& r = asimo();
  const Vec3 v(0.2, 0.1, -0.05);
  const LandmarkMotion m = constantVelocity(r, v, 2.0, 60.0);
  const LandmarkFrame stand = ik::robotLandmarks(r, r.standing_q);
  ik::IkOptions opt;
  const ik::Ends ends = ik::resamplingEnds(opt);
  const ik::LandmarkInterpolator in(m, stand, ends);
  const int l = static_cast<int>(Landmark::RHand);
  const double t0 = ends.lead_in;  // the clip's frame 0
  EXPECT_NEAR(in.leadIn(), opt.lead_in + opt.lead_in_ramp, 1e-12);
  EXPECT_LT((position(in, 0.0, l) - stand.p[l]).norm(), 1e-12);
  EXPECT_LT(velocity(in, 1e-4, l).norm(), 1e-6);  // at rest at the start
  EXPECT_LT((position(in, t0, l) - m.frames[0].p[l]).norm(), 1e-9);  // frame 0 at T_lead
  EXPECT_LT((velocity(in, t0, l) - v).norm(), 1e-4) << velocity(in, t0, l).transpose();  // entered at its velocity
  // At rest where the blend hands over to the ramp (both sides), no jump in position there.
  const double tb = ends.lead_in - ends.ramp;
  EXPECT_LT(velocity(in, tb - 1e-4, l).norm(), 1e-5);
  EXPECT_LT(velocity(in, tb + 1e-4, l).norm(), 1e-5);
  EXPECT_LT((position(in, tb - 1e-9, l) - position(in, tb + 1e-9, l)).norm(), 1e-8);
  // The return: continuous where it starts, the start frame reached and held, at rest.
  const double tr = in.returnStart();
  EXPECT_LT((position(in, tr - 1e-9, l) - position(in, tr + 1e-9, l)).norm(), 1e-8);
  EXPECT_LT(velocity(in, tr, l).norm(), 1e-4);
  EXPECT_GE(in.holdStart() - tr, ends.return_min - 1e-12);
  EXPECT_NEAR(in.duration() - in.holdStart(), ends.hold, 1e-12);
  EXPECT_LT((position(in, in.holdStart(), l) - stand.p[l]).norm(), 1e-12);
  EXPECT_LT((position(in, in.duration(), l) - stand.p[l]).norm(), 1e-12);
  // Its peak speed is the configured one or less (the return is 1.875 d / T at most).
  double peak = 0;
  for (double t = tr; t < in.holdStart(); t += 0.01) peak = std::max(peak, velocity(in, t, l).norm());
  EXPECT_LE(peak, ends.return_speed * (1 + 1e-3));
  // The old constructor keeps its meaning: no ramp, no return.
  const ik::LandmarkInterpolator plain(m, stand, 1.0, 0.3);
  EXPECT_NEAR(plain.duration(), 1.0 + 2.0 + 0.3, 1e-9);
}

TEST(TrajectoryEnds, IkTrajectoryStartsAndEndsAtRestInTheStandingPosture) {
  const Robot& r = asimo();
  test::SyntheticMotionSpec spec;
  spec.duration = 4.0;
  spec.ramp = 0.3;  // the clip starts and ends moving, away from the standing posture
  spec.arm_amplitude = 0.6;
  ik::IkOptions opt;
  test::SyntheticMotion gt = test::collisionFreeMotion(r, spec, opt.collision_influence);
  gt.landmarks.frames.erase(gt.landmarks.frames.begin(), gt.landmarks.frames.begin() + 60);  // start mid-motion
  gt.landmarks.frames.resize(gt.landmarks.frames.size() - 40);  // end mid-motion
  const ik::JointTrajectory tr = ik::solveIk(r, gt.landmarks, opt);
  const ik::IkSummary s = ik::summarize(r, tr);
  EXPECT_LE(s.max_velocity_ratio, 1.0);
  EXPECT_LE(s.max_limit_violation, 1e-9);
  const int n = tr.size();
  EXPECT_LT(tr.v[0].lpNorm<Eigen::Infinity>(), 1e-3);  // "at rest" as in the report (ends_at_rest): 4e-4 measured
  EXPECT_LT(tr.v[n - 1].lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT(tr.a[n - 1].lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT((tr.q[n - 1] - r.standing_q).lpNorm<Eigen::Infinity>(), 1e-6) << (tr.q[n - 1] - r.standing_q).transpose();
  // Without the return the trajectory ends where the clip left the arms.
  ik::IkOptions keep = opt;
  keep.return_to_standing = false;
  const ik::JointTrajectory tk = ik::solveIk(r, gt.landmarks, keep);
  EXPECT_GT((tk.q.back() - r.standing_q).lpNorm<Eigen::Infinity>(), 0.05);
}

// The punch as a whole-body motion loses balance (the actor steps): the output is cut before the loss,
// brought to rest and back to standing, and balanced.
TEST(TrajectoryEnds, ALostClipIsBroughtToRestBeforeTheLoss) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot& r = asimo();
  const SkeletonMotion motion = formats::readClip(corpus + "/mocap/bandai/dataset-1_punch_normal_001.bvh");
  PipelineOptions po;
  po.retarget.tasks = TaskMode::WholeBody;
  po.stop_before_loss = false;
  const ClipOutput lost = processMotion(r, motion, po);
  ASSERT_TRUE(lost.report.lost);
  EXPECT_FALSE(lost.report.stopped);
  po.stop_before_loss = true;
  const ClipOutput out = processMotion(r, motion, po);
  const FeasibilityReport& rep = out.report;
  std::printf("    lost at %.3f s; usable until %.3f s; output %.3f s, end speed %.2e\n", rep.lost_at, rep.usable_until,
              rep.duration, rep.end_speed);
  EXPECT_EQ(rep.verdict, Verdict::Infeasible);
  EXPECT_TRUE(rep.lost);
  EXPECT_TRUE(rep.stopped);
  EXPECT_NEAR(rep.lost_at, lost.report.lost_at, 1e-12);
  EXPECT_NEAR(rep.reference_time_outside, lost.report.reference_time_outside, 1e-12);  // the whole clip's reference
  EXPECT_LT(rep.usable_until, rep.lost_at);
  EXPECT_GT(rep.usable_until, out.result.lead_in);
  ASSERT_FALSE(rep.reasons.empty());
  EXPECT_NE(rep.reasons[0].find("balance lost"), std::string::npos);
  EXPECT_LT(rep.end_speed, 1e-3);
  EXPECT_LE(rep.output_time_outside, 0.0);  // balanced over the whole written output
  const int n = out.result.steps();
  for (int c = 7; c < out.result.q.cols; ++c) EXPECT_NEAR(out.result.q(n - 1, c), r.standing_q(c), 1e-3) << c;
  // Identical to the lost output up to the cut, less the reach of the smoothing before it: the landmark
  // pre-filter (3σ = 0.12 s), Catmull–Rom (2 frames) and the trajectory's B-spline kernel (4 knots of 4
  // samples): 0.19 s measured, 0.25 s asserted.
  const int same = static_cast<int>((rep.usable_until - 0.25) * out.result.rate);
  ASSERT_GT(same, 0);
  double diff = 0;
  int first = -1;
  for (int k = 0; k < std::min(out.result.steps(), lost.result.steps()); ++k)
    for (int c = 0; c < out.result.q.cols; ++c) {
      const double d = std::abs(out.result.q(k, c) - lost.result.q(k, c));
      if (k < same) diff = std::max(diff, d);
      if (d > 1e-9 && first < 0) first = k;
    }
  std::printf("    the outputs part at t = %.3f s (the cut at %.3f s)\n", first / out.result.rate, rep.usable_until);
  EXPECT_LT(diff, 1e-9);
}

}  // namespace
}  // namespace mrac
