// Replay of a whole-body trajectory in MuJoCo with real contacts: the independent check that a
// filtered motion stands (docs/verify.md). MuJoCo is used only behind lib/mrac/verify/mujoco_replay.cpp
// (target mrac::verify); this header shows no MuJoCo type, and its result types and statistics
// (replay_result.cpp) are part of mrac::core, so writers need no MuJoCo.
//
// The simulated robot is the MJCF that formats::writeMjcf writes for the same robot (same masses,
// inertias, axes, limits; one sphere per sole-polygon vertex; a floor). It starts from the first
// trajectory state, holds it for `settle` seconds so the contacts load, then is driven through the
// clip by joint torques only (the floating base is free):
//
//   τ_j = τ_ff,j + k_p,j (q_j,ref − q_j) + k_d,j (q̇_j,ref − q̇_j),  clamped to the URDF effort limit
//   k_p,j = ω² m_j,  k_d,j = 2 ζ ω m_j,  ω = 2π f_pd,  m_j = I_j + m_min
//
// where I_j is, for an upper-body joint, M_jj (our CRBA at the first state), and for a leg joint the
// inertia about its axis of everything it carries with the foot on the ground (the whole robot above
// an ankle), with its own bandwidth f_pd,leg;
// with the reference (q, q̇, τ_ff) interpolated linearly between output samples. The damping part acts
// through MuJoCo's implicit joint damping (dof_damping = k_d, Euler integrator) and +k_d q̇_ref as a
// force, so stiff gains stay stable. Everything measured comes from MuJoCo's state and contact forces.
#pragma once

#include <string>
#include <vector>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/robot.hpp"

namespace mrac::verify {

struct ReplayOptions {
  double timestep = 0.00025;  // simulation step [s]
  double settle = 0.3;  // hold the first state this long before the clip starts [s]
  double pd_bandwidth = 10.0;  // f_pd, upper body [Hz]
  double pd_leg_bandwidth = 1.5;  // f_pd,leg [Hz] (on the carried inertia: ankle pitch k_p ≈ 6 m g h)
  double pd_damping_ratio = 1.0;  // ζ
  double pd_min_inertia = 0.005;  // m_min [kg m²]
  bool clamp_torques = true;  // saturate at the URDF effort limits (joints without one: unclamped)
  double friction = 0.7;  // floor and sole sliding friction μ
  double contact_timeconst = 0.001;  // MuJoCo solref time constant of the sole contacts [s] (4 steps)
  // Verdict thresholds.
  double lift_tolerance = 0.001;  // a sole corner is on the floor when its lowest point is this close [m]
  double tip_time = 0.02;  // a foot not flat this long (continuously) tips [s]
  double slip_limit = 0.01;  // horizontal sole displacement beyond this slides [m]
  double fall_height = 0.15;  // pelvis this far below its reference height: fallen [m]
  double fall_tilt = 0.5;  // pelvis orientation this far from its reference: fallen [rad]
  // Stepping (ReplayInput::stance): a foot that lands is checked from this long after its stance
  // begins, its slip measured from where it is then (the landing itself may settle by a few mm).
  double landing_grace = 0.05;  // [s]
};

/// The trajectory to replay, at the output rate (row k at time k / rate).
struct ReplayInput {
  double rate = 200.0;
  const Table* q = nullptr;  // T × nq
  const Table* v = nullptr;  // T × nv
  const Table* tau = nullptr;  // T × nv (the first six columns are ignored: the base is not actuated)
  // T × 2 (right, left), stepping outputs (support/stance): 1 where the foot stands. Then only standing
  // feet are checked for tipping and sliding, each from where it stands after landing_grace, and the
  // verdict says "walks the clip"; null: both feet stand throughout, their slip from the start.
  const Table* stance = nullptr;
};

/// The MuJoCo geom of corner k of a sole (formats::writeMjcf writes them, replay finds them).
inline std::string soleCornerGeom(const std::string& sole_frame, int k) {
  return sole_frame + "_corner" + std::to_string(k);
}

enum class ReplayVerdict { Stands = 0, Tips, Slides, Falls };
const char* replayVerdictName(ReplayVerdict v);

/// Per output step, measured in the simulation (feet: 0 right, 1 left).
struct ReplaySeries {
  Table time{1};
  Table cop{3};  // centre of pressure of all sole contacts, world (z = 0)
  Table foot_cop[2] = {Table(3), Table(3)};  // per foot (NaN-free: the foot's sole centre when unloaded)
  Table foot_force[2] = {Table(3), Table(3)};  // contact force on each foot, world
  Table corners[2] = {Table(1), Table(1)};  // sole corners on the floor (within lift_tolerance)
  Table slip[2] = {Table(1), Table(1)};  // horizontal sole displacement since the start [m]
  Table base_height{1}, base_tilt{1};  // pelvis height [m]; angle of its z axis to the vertical [rad]
  Table base_error{1};  // pelvis orientation error to the reference [rad]
  Table tracking_error{1};  // max_j |q_j − q_j,ref| [rad or m]
  Table torque_use{1};  // max_j |τ_j| / effort limit_j of the applied torques
};

struct ReplayResult {
  ReplaySeries series;
  ReplayVerdict verdict = ReplayVerdict::Stands;
  std::vector<std::string> reasons;  // sentences
  int steps = 0;  // output steps simulated (< the trajectory's when it fell)
  int trajectory_steps = 0;
  double fall_time = -1, tip_time = -1, slide_time = -1;  // first time [s], −1 never
  int corners_per_foot[2] = {0, 0};
  double max_slip[2] = {0, 0};
  double not_flat_time[2] = {0, 0};  // total time each foot had a corner off the floor [s]
  double max_lift[2] = {0, 0};  // highest sole corner above the floor, per foot [m]
  double max_base_error = 0, max_tracking_error = 0, rms_tracking_error = 0;
  double max_torque_use = 0, saturated_time = 0;  // saturated_time: some joint at its limit [s]
  double min_total_normal_force = 0, max_total_normal_force = 0;
  double wall_seconds = 0;
  bool stepping = false;  // replayed with a stance schedule (ReplayInput::stance)
  int landings = 0;  // stepping: stances begun after the start (feet that landed)
  ReplayOptions options;
  // Every simulation step tried for this verdict, coarsest first (step_check.hpp); empty when not checked.
  struct StepTrial {
    double timestep = 0;
    ReplayVerdict verdict = ReplayVerdict::Stands;
  };
  std::vector<StepTrial> step_check;
  bool step_converged = true;  // false: the verdict still changed at the finest step tried
};

/// How far the simulated CoP is from a ZMP series (horizontal distance, steps where the trajectory's
/// ZMP is finite and the simulated robot has ground contact).
struct CopAgreement {
  int samples = 0;
  double median = 0, p95 = 0, max = 0;  // [m]
};
CopAgreement copAgreement(const ReplaySeries& s, const Table& zmp, int first_step = 0);

/// A clip's verification: the filtered output and (when recorded) the unfiltered reference, both
/// replayed the same way, and how well each simulated CoP agrees with the ZMP mrac computed.
struct Verification {
  std::string simulator;  // MuJoCo's version
  ReplayResult filtered;
  bool has_reference = false;
  ReplayResult reference;
  CopAgreement filtered_agreement;  // simulated CoP vs the filtered ZMP (zmp/output)
  CopAgreement reference_agreement;  // simulated CoP of the reference replay vs the reference ZMP
};

/// MuJoCo's version (mrac::verify only).
std::string simulatorVersion();

/// Simulates `in` on `robot` with the MuJoCo model `mjcf` (formats::writeMjcf with the floor and the
/// config's soles). Throws std::runtime_error when MuJoCo rejects the model or it does not match the
/// robot (joint names, dimensions, sole corner geoms), or when the input tables do not fit the robot.
ReplayResult replay(const Robot& robot, const std::string& mjcf, const ReplayInput& in, const ReplayOptions& opt);

}  // namespace mrac::verify
