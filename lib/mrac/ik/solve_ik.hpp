// Batch IK of a whole clip: LandmarkMotion → smooth whole-body joint trajectory at the control rate.
//
//   1. Resample: landmarks at t_k = k Δt (landmark_resampling; lead-in from the standing posture).
//   2. CCLIK per control step (cclik): raw q_k, k = 0 .. N−1, q_0 = the standing posture.
//   3. Smooth (trajectory_smoothing): y_k = [p_B (3), ψ θ φ (Z-Y-X angles of R_B, yaw unwrapped),
//      upper-body joints] → y_s, ẏ_s, ÿ_s analytically (B-spline kernel, convex weights: the
//      upper-body position and velocity bounds of the raw steps hold exactly).
//   4. Base: R_B = Rz(ψ)Ry(θ)Rx(φ), ω_W = ψ̇ e_z + θ̇ e₂ + φ̇ e₃ (e₂ = Rz e_y, e₃ = Rz Ry e_x),
//      ω̇_W = ψ̈ e_z + θ̈ e₂ + φ̈ e₃ + θ̇ ψ̇ e_z × e₂ + φ̇ (ψ̇ e_z + θ̇ e₂) × e₃;
//      v_B = [R_Bᵀ ω_W; R_Bᵀ ṗ_B], v̇_B = [R_Bᵀ ω̇_W; R_Bᵀ p̈_B − ω_B × v_B].
//   5. Legs from the smoothed base by double_support: exact leg IK for q, and q̇, q̈ with both soles'
//      velocities and accelerations zero (eq. 19–20), so the legs agree with fixed feet exactly.
//   6. Status per sample: the CCLIK's (converged, limits, QP) and, re-evaluated on the output,
//      hand errors, capsule clearance and sole errors.
#pragma once

#include <functional>
#include <memory>

#include <string>
#include <vector>

#include "mrac/ik/cclik.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/mocap/landmarks.hpp"
#include "mrac/row_spill.hpp"
#include "mrac/table.hpp"

namespace mrac::ik {

struct JointTrajectory {
  std::string robot;  // robot name
  std::string source;  // the clip
  double rate = 0;  // Hz; sample k is at t = k / rate
  double lead_in = 0;  // s: the clip's frame 0 is at t = lead_in
  Table q, v, a;  // rows: samples; nq, nv, nv columns (v, a: base in body coordinates)
  std::vector<Pose> torso_target;  // the base pose the pelvis landmark asked for (before limits)
  std::vector<IkFrameStatus> status;  // per sample
  // Spilled (solveIk given a spill): q, v, a have their columns and no rows; sample k is the spill's
  // row k, [q v a] (nq + 2 nv doubles). Read either form with TrajectoryRows.
  std::shared_ptr<RowSpill> spill;
  int spilled_samples = 0;
  int size() const { return spill ? spilled_samples : static_cast<int>(q.size()); }
};

/// A trajectory's samples, from its tables or a block of kBlock samples of its spill at a time (in
/// order is fastest: each block is read once; any order works). The maps are valid until the next at().
class TrajectoryRows {
 public:
  static constexpr int kBlock = 1024;
  explicit TrajectoryRows(const JointTrajectory& t);
  struct Row {
    Eigen::Map<const VecX> q, v, a;
  };
  Row at(int k);

 private:
  const JointTrajectory& t_;
  int nq_, nv_;
  std::vector<double> block_;  // samples [first_, first_ + count_) of the spill
  int first_ = 0, count_ = 0;
};

/// How step 1 begins and ends the resampled landmarks (lead-in with its ramp, lead-out, return, hold).
Ends resamplingEnds(const IkOptions& options);
/// Progress of a long computation: `done` of `total` steps (called often; the callee throttles).
using StepProgress = std::function<void(int done, int total)>;

struct IkSummary {
  int samples = 0;
  int not_converged = 0;
  double hand_error_median[2] = {0, 0}, hand_error_p95[2] = {0, 0};  // m, world, over samples with a target
  double min_capsule_distance = 0;  // m
  int min_capsule_pair = -1;  // robot.capsule_pairs index of that minimum (−1: no pairs)
  int min_capsule_sample = -1;  // the sample where it was reached
  double max_foot_position_error = 0;  // m
  double max_foot_rotation_error = 0;  // rad
  double max_limit_violation = 0;  // rad (m): how far any joint went past a position limit
  double max_velocity_ratio = 0;  // max |q̇_j| / velocity limit_j (≤ 1 honours the URDF)
  int torso_limited = 0, legs_unreachable = 0, torso_held = 0, qp_fallback = 0;  // samples
};

/// Runs the whole pipeline. Throws std::invalid_argument for bad options or an empty motion.
/// `progress`, when set, is told of the CCLIK steps (the bulk of the time), and of the end.
JointTrajectory solveIk(const Robot& robot, const LandmarkMotion& motion, const IkOptions& options = {},
                        const StepProgress& progress = {}, IkSummary* summary = nullptr,
                        std::shared_ptr<RowSpill> spill = nullptr);
/// The same trajectory (bit for bit), with motion's own frames low-passed in place by the pre-filter
/// (smoothLandmarksInPlace): they are the landmarks the IK tracked afterwards. No copy of the clip's
/// landmarks (0.9 kB per control step at 120 Hz mocap and 200 Hz control; issue 18).
/// summary given: the per-sample status is summarised as the samples are made (IkSummaryAccumulator,
/// the numbers summarize gives) and not kept (status and torso_target empty).
///
/// Streamed (issue 18): the CCLIK runs ahead of the output by the smoothing kernel's half width L, and
/// only rings of the 2L + 1 samples the kernel reaches are held (raw q, the smoothed coordinates y, the
/// status and torso target), not the whole clip's (0.6 kB per control step, 0.8 kB with the status).
/// The start and hold blends are per sample (the hold's length and the extension that may follow are
/// known at the hold's first sample, before the output reaches it).
/// spill given: the samples go to it as they are made, kBlock at a time (the trajectory is spilled:
/// no q, v, a rows in memory, 1 kB per control step less for the rest of the pipeline; issue 18).
JointTrajectory solveIkInPlace(const Robot& robot, LandmarkMotion& motion, const IkOptions& options = {},
                               const StepProgress& progress = {}, IkSummary* summary = nullptr,
                               std::shared_ptr<RowSpill> spill = nullptr);

/// The summary built a sample at a time (solveIk's streamed form; summarize is it over a trajectory):
/// counts and maxima as they go, the hand errors kept for their median and 95th percentile (16 B per
/// sample).
class IkSummaryAccumulator {
 public:
  explicit IkSummaryAccumulator(const Robot& robot);
  /// Sample k = the number added so far: its status and output q, v.
  void add(const IkFrameStatus& status, const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v);
  IkSummary finish() const;

 private:
  const Robot& robot_;
  IkSummary s_;
  std::vector<double> hand_error_[2];
};

IkSummary summarize(const Robot& robot, const JointTrajectory& trajectory);

}  // namespace mrac::ik
