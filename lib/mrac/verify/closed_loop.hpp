// Closed-loop replay (paper §VII, docs/verify.md "closed loop"): the MRAC filter drives a
// torque-controlled MuJoCo robot and the measured state feeds back into it at every control step.
// MuJoCo is used only behind lib/mrac/verify/mujoco_replay.cpp (target mrac::verify); this header
// shows no MuJoCo type.
//
// The simulated robot is the same MJCF as replay.hpp's (formats::writeMjcf with the floor and the
// soles). It starts at rest in the first reference state; the filter is reset there (the feet fixed
// where they are) and holds that state for `sim.settle` seconds so the contacts load; then, at each
// control step t_n = n / control_rate of the clip:
//
//   (q, q̇)   = MuJoCo's state (free joint converted to our base coordinates)
//   filter.setState(q, q̇)
//   step     = filter.step(q_ref(t_n), q̇_ref(t_n), q̈_ref(t_n))     reference interpolated from the
//                                                                    output rate (linear, base nlerp)
//   τ_j      = step.tau(model.jointV(j)), clamped to the URDF effort limit, held for the control period
//              (zero-order hold over several MuJoCo steps); the base is not actuated, no PD, no damping
//
// Measured per control step (at its first MuJoCo step, the contact forces that τ_n produces at the
// state the filter saw): the CoP of the sole contacts, per-foot forces, corners, lift and slip,
// the pelvis, the applied torques; beside them the filter's reference, commanded and output ZMP.
// The verdict and its thresholds are replay.hpp's (stands, tips, slides, falls); a filter that gives
// up (`lost`) ends the run as a fall at that step.
#pragma once

#include <string>

#include "mrac/filter/mrac_filter.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::verify {

struct ClosedLoopOptions {
  ReplayOptions sim;  // time step, settle, contacts, friction, verdict thresholds (PD gains unused)
  double control_rate = 1000.0;  // Hz: the filter's rate in the loop (dt = 1 / control_rate); docs/verify.md
  FilterOptions filter;  // the filter's settings (dt is set from control_rate)
};

/// The reference (IK) trajectory at the output rate (row k at time k / rate).
struct ClosedLoopInput {
  double rate = 200.0;
  const Table* q = nullptr;  // T × nq
  const Table* v = nullptr;  // T × nv
  const Table* a = nullptr;  // T × nv
  const Table* preview = nullptr;  // T × 3 (torso/preview), or none: the torso preview the output was
                                   // filtered with, its velocity and acceleration the central differences
                                   // of the plan (MracFilter::setTorsoPreview), interpolated as the reference
};

/// Per control step, what the filter computed from the measured state (nj = actuated joints).
struct ClosedLoopSeries {
  Table zmp_reference{3};  // ZMP of the reference (desired) motion (paper fig. 8, dotted)
  Table zmp_commanded{3};  // ZMP of the command before modification
  Table zmp_output{3};  // ZMP of the filter's output, the modified ZMP (fig. 9, dotted)
  Table output_distance{1};  // signed distance of the output ZMP to the shrunk support [m] (< 0 inside)
  Table mode{1};  // FilterMode
  Table delta{6};  // torso modification Δ [rotation vector; position]
  Table torso_error{1};  // |p_pelvis,measured − p_torso,modified| [m]
  Table lift[2] = {Table(1), Table(1)};  // highest sole corner above the floor, per foot [m]
  Table tau;  // applied joint torques (nj, model joint order) [N m or N]
};

struct ClosedLoopResult {
  ReplayResult replay;  // measured series at the control rate, verdict, reasons, summary figures
  ClosedLoopSeries filter;  // same rows as replay.series
  CopAgreement output_agreement;  // measured CoP vs the filter's output (modified) ZMP
  CopAgreement reference_agreement;  // measured CoP vs the reference (desired motion) ZMP
  std::string simulator;  // MuJoCo's version
  double control_rate = 0;  // Hz
  int substeps = 0;  // MuJoCo steps per control step
  double support_margin = 0;
  ModificationMode modification = ModificationMode::Exact;
  DistributionMode distribution = DistributionMode::Auto;
  bool filter_lost = false;
  double lost_time = -1;  // s, −1 never
  std::string lost_reason;
  double modified_time = 0;  // s the filter was modifying
  double max_torso_error = 0;  // m
  std::string note;  // how the reference was obtained when not as recorded (empty otherwise)
};

/// Names as in the CLI and the outputs: "exact", "paper"; "auto", "geometric", "optimised".
const char* modificationName(ModificationMode m);
const char* distributionName(DistributionMode d);

/// Runs the closed loop of `in` on `robot` with the MuJoCo model `mjcf`. Throws std::runtime_error
/// when MuJoCo rejects the model or it does not match the robot, std::invalid_argument when the
/// tables do not fit the robot or a rate or step is not positive.
ClosedLoopResult closedLoopReplay(const Robot& robot, const std::string& mjcf, const ClosedLoopInput& in,
                                  const ClosedLoopOptions& opt);

}  // namespace mrac::verify
