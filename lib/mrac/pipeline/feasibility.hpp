// The feasibility report of one clip (docs/formats.md): a verdict with its reasons and the numbers
// behind it, computed from the recorded filter output. Plain data; the JSON/HTML writers are in formats/.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrac/pipeline/clip_result.hpp"

namespace mrac {

enum class Verdict { FeasibleAsIs = 0, FeasibleAfterFiltering = 1, Infeasible = 2 };
const char* verdictName(Verdict v);  // "feasible_as_is", "feasible_after_filtering", "infeasible"

struct FeasibilityOptions {
  double friction_coefficient = 0.7;  // μ the feet may use (friction use above it is infeasible)
  double zmp_tolerance = 1e-6;  // [m] output ZMP this far outside the true support still counts as inside
  // A standing foot carrying less than this fraction of the normal force is unloaded (foot_unloaded_time).
  double unloaded_fraction = 0.01;
};

struct JointUse {
  std::string name;
  double position = 0, velocity = 0,
         torque = 0;  // peak fraction of the limit (position: of the half range from the centre)
  // The joint rests at a position limit in the standing posture, by design (robot.standing_q at a bound,
  // e.g. a finger with lower = upper): its position use is not a limit reached, and is left out of
  // peak.position and of the reasons.
  bool rests_at_limit = false;
  // What the reference (the IK's motion, before the filter) asks of the joint: the peak fraction of its
  // torque limit over the whole clip, past a lost step too (a leg joint's with the reference's ground
  // wrench clamped to the soles, which the filter changes). A joint that is not a leg joint keeps this
  // torque whatever the filter does, which moves only the torso: beyond 1 it is a limit the motion itself
  // breaks on this robot, balanced or not.
  double reference_torque = 0;
  bool leg = false;  // on a chain from the base to a foot
};

struct FeasibilityReport {
  Verdict verdict = Verdict::FeasibleAsIs;
  std::vector<std::string> reasons;
  int steps = 0;
  double duration = 0, rate = 0;
  double support_margin = 0;
  // Reference motion.
  double reference_time_outside = 0;  // [s] reference ZMP outside the shrunk support
  double reference_max_excursion = 0;  // [m] largest distance outside the shrunk support
  double reference_time_outside_true = 0;  // [s] outside the support itself
  // Filtered motion.
  double output_min_margin = 0;  // [m] smallest distance of the output ZMP inside the true support (< 0: outside)
  double output_time_outside = 0;  // [s] output ZMP outside the true support
  double modified_time = 0;  // [s] steps in modifying mode
  double max_torso_shift = 0;  // [m] largest horizontal torso modification
  double max_torso_rotation = 0;  // [rad]
  double longest_synchronisation = 0;  // [s]
  double flight_time = 0;  // [s]
  // [s] both feet standing and one of them carrying under unloaded_fraction of the normal force: the ZMP
  // on the support's edge beyond that sole. A position-controlled robot (the PD replay) tips or lifts
  // such a foot (CMU 13_26 on ASIMO: the filter alone unloaded the left sole for 0.15 s at once, and it
  // tipped in MuJoCo).
  double foot_unloaded_time = 0;
  double max_f_t = 0;  // torso residual
  double max_residual_paper = 0, max_residual_exact = 0;  // [m]
  // Limits.
  std::vector<JointUse> joints;
  JointUse peak;  // the largest fraction of each kind over all joints (name of the torque peak)
  double friction_use[2] = {0, 0};  // max tangential / normal force per foot
  double max_yaw_moment[2] = {0, 0};  // [N m]
  int distribution_counts[6] = {0, 0, 0, 0, 0, 0};
  bool finite = true;  // no NaN/Inf in the trajectories
  // The filter gave up (MracFilter::lost): the output ends at lost_at.
  bool lost = false;
  double lost_at = 0, reference_duration = 0;  // [s]
  std::string lost_reason;
  // What the output trajectory is safe for (docs/formats.md "trajectory"): it follows the clip up to
  // usable_until [s, output time: the clip's end when balance was kept; the output's end when the filter
  // ran on a given trajectory], and starts and ends at rest in the standing posture. A lost clip's
  // output is the clip up to some time before the loss, then brought to rest and back to standing by
  // the IK and balanced by the filter (processMotion: stopped); where no such stop balances, the output
  // ends where balance was lost, moving (stopped false, usable_until 0).
  double usable_until = 0;  // [s]
  double clip_start = 0,
         clip_duration = 0;  // [s] the clip's frame 0 in output time (the lead-in), its length as replayed
  bool stopped = false;
  double start_speed = 0, end_speed = 0;  // max |v| (rad/s, m/s) over the joints and the base, first and last step
  // Upstream IK (filled by processMotion; absent when the filter ran on a given trajectory).
  bool ik_available = false;
  double ik_hand_error_median[2] = {0, 0}, ik_hand_error_p95[2] = {0, 0};  // [m] right, left
  double ik_min_capsule_distance = 0, collision_margin = 0;  // [m]
  // Where that smallest clearance was (ik::IkSummary): the two capsules' links and their indices in the
  // config's collision_capsules, and the time [s]; index −1 when no pair was checked. Recorded in the
  // report (ik.min_self_collision_pair) so that mrac report and verify state the clearance reason again.
  std::string ik_min_capsule_links[2];
  int ik_min_capsule_index[2] = {-1, -1};
  double ik_min_capsule_at = 0;
  int ik_not_converged = 0, ik_torso_limited = 0, ik_legs_unreachable = 0;  // samples
  // Task mode (mocap/landmarks.hpp; filled by processMotion, empty when the filter ran on a given trajectory).
  std::string tasks, tasks_requested, tasks_reason;  // "whole-body" | "upper-body"; requested may be "auto"
  double actor_foot_travel = 0, actor_turn = 0;  // [m] robot scale, [rad]
  // The actor's contact phases (mocap/contact_phases.hpp; filled by processMotion): steps per foot
  // [right, left], time with both feet off the ground, the sentence, and each foot's stance phases as
  // [begin, end) in seconds of the clip as replayed (at the speed asked; its first frame kept = 0, which
  // is clip_start in output time).
  int actor_steps[2] = {0, 0};
  double actor_flight = 0;  // [s]
  std::string actor_contacts;
  std::vector<std::pair<double, double>> actor_stance[2];
  std::vector<std::pair<double, double>> actor_flight_phases;  // [begin, end) s, both feet off the ground
  // Timing (processMotion): the speed asked, Froude timing on or off, the retargeting's leg scale
  // (robot / actor leg length) and the playback speed used (speed / √leg_scale with Froude timing).
  double speed = 1, leg_scale = 1, playback_speed = 1;
  bool froude_timing = false;
  // The torso preview (filter/zmp_preview.hpp; filled by processMotion and filterTrajectory): the mode
  // asked ("off", "auto", "on"), whether the output was filtered with it, its figures, and when and why
  // the filter without it (the paper's) lost balance (lost_without_at −1: it did not, or was not run).
  std::string preview_mode;
  bool preview_used = false;
  double preview_max_offset = 0, preview_max_correction = 0;  // [m] torso offset, ZMP correction asked
  double preview_com_height = 0, preview_rho = 0;  // [m] pendulum height; CoM per torso displacement
  double preview_lost_without_at = -1;  // [s]
  std::string preview_lost_without_reason;
  // [s] the filter without the preview kept balance but left a foot unloaded this long (foot_unloaded_time),
  // which auto then planned the preview for; 0: it did not, or was not run.
  double preview_unloaded_without = 0;
  // Stepping (--tasks stepping, docs/stepping.md; filled by processMotion): the footstep plan, the IK
  // per phase and the output's stance feet.
  struct Stepping {
    bool used = false;
    int footholds[2] = {0, 0};  // [right, left]
    int unreachable_frames[2] = {0, 0};  // plan frames whose foothold is beyond the leg (FootPlan)
    double max_reach[2] = {0, 0};  // fraction of the leg
    int torso_lowered = 0;  // IK samples where reach lowered or brought in the torso
    double max_torso_lowering = 0;  // [m]
    int legs_unreachable = 0;  // IK samples whose legs missed a sole target by more than 1 mm
    double max_stance_drift = 0;  // [m] the output's stance soles from their footholds, largest
    double single_support_time = 0, double_support_time = 0;  // [s] of the output
  } stepping;
};

FeasibilityReport assessFeasibility(const Robot& robot, const ClipResult& result, double support_margin,
                                    const FeasibilityOptions& options = {});

/// assessFeasibility as running statistics over a record given in pieces (the first stage of streaming
/// a clip, docs/architecture.md "Streaming a long clip"): add() the clip's rows in order, in chunks of
/// any length (a ClipResult holding the next rows: one filter step, a writer's block, or the whole
/// record), then finish() once. The same sums in the same order as assessFeasibility, which is this over
/// one chunk: the report is identical whatever the chunks. Holds nothing per step (one row of v).
class FeasibilityAccumulator {
 public:
  FeasibilityAccumulator(const Robot& robot, double rate, double support_margin,
                         const FeasibilityOptions& options = {});
  void add(const ClipResult& rows);
  FeasibilityReport finish();

 private:
  const Robot& robot_;
  FeasibilityOptions options_;
  FeasibilityReport rep_;
  double dt_, sync_run_ = 0;
  bool finite_ = true;
  VecX last_v_;  // the last row of v added (end_speed)
};

/// Adds one step of the reference to the report's reference statistics: its ZMP's signed distance to
/// the shrunk and to the true support (a step without ZMP, `supported` false, is outside both).
/// assessFeasibility calls it for every recorded step; the steps past a lost one, which are not in the
/// record, go through it too, so that both supports are counted the same way over the whole clip.
void addReferenceStep(FeasibilityReport& report, bool supported, double distance_shrunk, double distance_true,
                      double dt);

/// Adds one step of the reference's torques `tau` (nv) to each joint's reference_torque: the steps past
/// a lost one (the recorded ones come from the record's reference_tau).
void addReferenceTorques(FeasibilityReport& report, const Model& model, const Eigen::Ref<const VecX>& tau);

/// The filter gave up at `lost_at` [s] (reference_duration set): the verdict becomes infeasible and the
/// first reason says when, why, and how long the reference ZMP is outside each support.
void markLost(FeasibilityReport& report, double lost_at, const std::string& reason);
/// The output was filtered with the torso preview (report.preview_used and its figures set): a reason
/// saying so, with the figures, and when the filter without it lost balance (preview_lost_without_at) or
/// left a foot unloaded (preview_unloaded_without); on a stopped output (markStopped, before or after)
/// it begins "the output up to the stop is balanced with the torso preview".
void markPreviewed(FeasibilityReport& report);
/// The IK's self-collision clearance (ik_min_capsule_distance) fell below the margin it keeps
/// (collision_margin): a reason naming the capsule pair and the time, added to a verdict that is not
/// already infeasible (processMotion for a run; mrac report and verify from the recorded figures).
void addClearanceReason(FeasibilityReport& report);
/// The clip's last frame followed, in output time (the report page marks it): the cut of a stopped
/// output, else the clip's end (0 when the report does not know where the clip lies).
inline double clipEnd(const FeasibilityReport& r) {
  return r.stopped ? r.usable_until : r.clip_duration > 0 ? r.clip_start + r.clip_duration : 0.0;
}
/// `report`, of an output that leaves the clip at `until` [s] and is brought to rest (stopped), is that
/// of the clip whose filter lost balance as `lost` says: its reference statistics over the whole clip,
/// its verdict and first reason (markLost), usable until `until`.
void markStopped(FeasibilityReport& report, const FeasibilityReport& lost, double until);

}  // namespace mrac
