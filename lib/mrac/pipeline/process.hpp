// One clip through the whole pipeline (everything after reading the file):
//   skeleton motion → retarget (landmarks) → CCLIK (joint trajectory at the control rate)
//   → MRAC filter (balanced motion, torques, foot wrenches) → per-step record → feasibility report.
// Pure library code: readers and writers are the caller's (formats/, tool/).
#pragma once

#include <functional>

#include "mrac/filter/zmp_preview.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac {

/// The torso preview (zmp_preview.hpp, beyond the paper): off (the paper's time-local filter alone),
/// auto (only for a clip the filter alone loses: planned from its reference ZMP, the filter run again
/// with it, kept when it balances), on (always planned and used).
enum class PreviewMode { Off, Auto, On };
const char* previewModeName(PreviewMode m);
/// "off", "auto", "on"; throws std::invalid_argument otherwise.
PreviewMode parsePreviewMode(const std::string& name);

struct PipelineOptions {
  RetargetOptions retarget;
  ik::IkOptions ik;
  FilterOptions filter;  // filter.dt is set from ik.rate
  FeasibilityOptions feasibility;
  double speed = 1.0;  // > 1 replays the clip faster (the paper's speed study)
  // Froude timing (beyond the paper, issue 12): the clip retimed for the robot's size, t_robot =
  // t_actor √(l_robot / l_actor) with l the leg lengths (retargeting's leg_scale s): a robot with legs
  // half the actor's plays the clip √2 times faster, dynamically similar (the same Froude number
  // v²/(g l)). On top of `speed`: the playback speed is speed / √s.
  bool froude_timing = false;
  // A clip whose filter loses balance: its output is the clip up to a time before the loss, brought
  // to rest and back to standing (the first of 0.5, 1, 2, 4, 8 s before that balances), so that no
  // output ends moving (FeasibilityReport::stopped, usable_until). false: the output ends at the loss.
  bool stop_before_loss = true;
  PreviewMode preview = PreviewMode::Auto;
  ZmpPreviewOptions preview_options;
  // When set, told of the progress of the IK and the filter ("IK", "filter"; done of total steps), often:
  // the callee throttles (mrac run --progress).
  std::function<void(const char* phase, int done, int total)> progress;
  // When set, each filter run's record is streamed to a sink it makes (ClipResult::sink: mrac run's
  // temporary HDF5, issue 18): the record keeps in memory only the sink's tables, the report is
  // accumulated chunk by chunk (the same bits as assessFeasibility). Not in stepping mode (--tasks
  // stepping records in memory).
  std::function<std::shared_ptr<RecordSink>()> record_sink;
  // When set, the IK's trajectory goes to a spill it makes (one per IK run: mrac run's unnamed temporary
  // file beside the output, issue 18) instead of memory, and each filter run reads it back in blocks
  // (ik::TrajectoryRows). The record keeps its reference q itself (the page reads it). Not in stepping
  // mode.
  std::function<std::shared_ptr<RowSpill>()> trajectory_spill;
  // Upper-body mode (retarget.tasks, docs/mocap.md "Task modes"): the torso is the IK's to place, so it
  // balances (com_gain) and moves calmly: its follower's bounds replace ik's. Whole-body mode uses ik's.
  struct UpperBody {
    double com_gain = 4.0;  // IkOptions::com_gain (1/s)
    double torso_max_acceleration = 1.0;  // IkOptions::torso_max_acceleration (m/s²)
    double torso_max_angular_acceleration = 2.0;  // IkOptions::torso_max_angular_acceleration (rad/s²):
                                                  // a 0.5 rad bow in 1 s
  } upper_body;
};

struct ClipOutput {
  LandmarkMotion landmarks;  // processMotion: rate, source and task mode only (the frames are
                             // released once the IK has them: 0.9 kB per control step)
  ik::JointTrajectory trajectory;  // the IK reference the filter balanced; processMotion keeps its rate,
                                   // lead-in and names only: its q, v, a become result.reference_q, v, a
                                   // (moved, not copied) or are in its spill (trajectory_spill), its status
                                   // and torso targets are summarised as they are made (ik_summary)
                                   // (docs/performance.md "Memory per control step")
  ik::IkSummary ik_summary;
  LandmarkTrack actor;  // the retargeted landmarks, decimated (the report's viewer draws the actor)
  ClipResult result;
  FeasibilityReport report;
  double seconds_retarget = 0, seconds_ik = 0, seconds_filter = 0;
};

/// The IK options processMotion uses for landmarks made in `tasks` mode: o.ik, with o.upper_body's
/// balance task and torso bounds in upper-body mode.
ik::IkOptions ikOptionsFor(const PipelineOptions& o, TaskMode tasks);
/// The same, then the robot config's IK settings over them (RobotConfig::ik_settings, config "ik"):
/// what processMotion runs. Throws std::invalid_argument naming a setting out of its range.
ik::IkOptions ikOptionsFor(const Robot& robot, const PipelineOptions& o, TaskMode tasks);

/// The factor by which the clip's frame rate is multiplied: o.speed, divided by √leg_scale with
/// froude_timing.
double playbackSpeed(const PipelineOptions& o, double leg_scale);

/// The run with the torso preview kept over the run without it (filterTrajectory, filterStepping): its
/// result and report moved into `out`, with the first run's loss (preview_lost_without_at, _reason) or
/// unloading (preview_unloaded_without) recorded, marked previewed when it balances.
void keepPreviewedRun(ClipOutput& out, ClipOutput& previewed);
/// The preview's figures in a report of a run made with it (preview_used, its offset, correction,
/// pendulum height and ρ).
void recordPreview(FeasibilityReport& report, const TorsoPreview& preview);

/// Throws std::invalid_argument for bad options, MocapError for an unusable motion.
ClipOutput processMotion(const Robot& robot, const SkeletonMotion& motion, const PipelineOptions& options);

/// The filter part alone, on a given reference trajectory (rate = the trajectory's).
void filterTrajectory(const Robot& robot, const ik::JointTrajectory& reference, const PipelineOptions& options,
                      ClipOutput& out);

}  // namespace mrac
