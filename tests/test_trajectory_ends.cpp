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

// The IK is streamed (issue 18): the hold's extension is found at the hold's first sample, while the
// output is L samples behind, and the summary is built as the samples are made. A hold too short for
// the blend back to standing (0.05 s) makes the trajectory longer than the CCLIK's samples; it still
// ends at rest in the standing posture, and the summary form gives the same trajectory to the bit and
// the summary summarize() gives of the kept status.
TEST(TrajectoryEnds, AShortHoldIsExtendedAndTheSummaryFormIsTheSameTrajectory) {
  const Robot& r = asimo();
  test::SyntheticMotionSpec spec;
  spec.duration = 3.0;
  spec.ramp = 0.3;
  spec.arm_amplitude = 0.6;
  ik::IkOptions opt;
  opt.hold = 0.2;
  opt.max_acceleration = 0.05;  // rad/s²: the blend's acceleration bound makes it longer than the hold
  test::SyntheticMotion gt = test::collisionFreeMotion(r, spec, opt.collision_influence);
  gt.landmarks.frames.resize(gt.landmarks.frames.size() - 40);  // end mid-motion, away from standing
  LandmarkMotion smoothed = gt.landmarks;  // what the IK resamples (the return's length depends on it)
  ik::smoothLandmarksInPlace(smoothed, opt.landmark_smoothing);
  const ik::LandmarkInterpolator interp(smoothed, ik::robotLandmarks(r, r.standing_q), ik::resamplingEnds(opt));
  const int cclik = static_cast<int>(std::floor(interp.duration() * opt.rate + 1e-9)) + 1;
  const ik::JointTrajectory tr = ik::solveIk(r, gt.landmarks, opt);
  const int n = tr.size();
  EXPECT_GT(n, cclik + 10) << "the blend back to standing needs more than the 0.2 s hold";
  EXPECT_EQ(static_cast<int>(tr.status.size()), n);
  EXPECT_EQ(static_cast<int>(tr.torso_target.size()), n);
  EXPECT_LT(tr.v[n - 1].lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT(tr.a[n - 1].lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT((tr.q[n - 1] - r.standing_q).lpNorm<Eigen::Infinity>(), 1e-6);
  const ik::IkSummary kept = ik::summarize(r, tr);
  EXPECT_LE(kept.max_velocity_ratio, 1.0);

  ik::IkSummary streamed;
  const ik::JointTrajectory ts = ik::solveIk(r, gt.landmarks, opt, {}, &streamed);
  EXPECT_TRUE(ts.status.empty());
  EXPECT_TRUE(ts.torso_target.empty());
  ASSERT_EQ(ts.size(), n);
  EXPECT_EQ(ts.q.data, tr.q.data);
  EXPECT_EQ(ts.v.data, tr.v.data);
  EXPECT_EQ(ts.a.data, tr.a.data);
  EXPECT_EQ(streamed.samples, kept.samples);
  EXPECT_EQ(streamed.not_converged, kept.not_converged);
  for (int h = 0; h < 2; ++h) {
    EXPECT_EQ(streamed.hand_error_median[h], kept.hand_error_median[h]);
    EXPECT_EQ(streamed.hand_error_p95[h], kept.hand_error_p95[h]);
  }
  EXPECT_EQ(streamed.min_capsule_distance, kept.min_capsule_distance);
  EXPECT_EQ(streamed.min_capsule_pair, kept.min_capsule_pair);
  EXPECT_EQ(streamed.min_capsule_sample, kept.min_capsule_sample);
  EXPECT_EQ(streamed.max_foot_position_error, kept.max_foot_position_error);
  EXPECT_EQ(streamed.max_foot_rotation_error, kept.max_foot_rotation_error);
  EXPECT_EQ(streamed.max_limit_violation, kept.max_limit_violation);
  EXPECT_EQ(streamed.max_velocity_ratio, kept.max_velocity_ratio);
  EXPECT_EQ(streamed.torso_limited, kept.torso_limited);
  EXPECT_EQ(streamed.legs_unreachable, kept.legs_unreachable);
  EXPECT_EQ(streamed.torso_held, kept.torso_held);
  EXPECT_EQ(streamed.qp_fallback, kept.qp_fallback);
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
