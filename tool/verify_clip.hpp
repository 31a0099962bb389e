// The MuJoCo replay of a clip's output (mrac verify, and --verify on run and batch): the simulation
// model written from the robot's files, the filtered output and the unfiltered reference replayed
// the same way (lib/mrac/verify/replay.hpp), and the closed loop of the MRAC filter on the recorded
// reference (mrac verify --mode closed-loop, lib/mrac/verify/closed_loop.hpp); docs/verify.md.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/pipeline/feasibility.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::tool {

struct VerifySettings {
  double pd_bandwidth = verify::ReplayOptions().pd_bandwidth;  // Hz
  double pd_leg_bandwidth = verify::ReplayOptions().pd_leg_bandwidth;  // Hz
  double sim_timestep = verify::ReplayOptions().timestep;  // s
  bool sim_step_check = true;  // a verdict other than "stands" rechecked at half the step (verify/step_check.hpp)
  double slip_limit = verify::ReplayOptions().slip_limit;  // m
  double contact_timeconst = verify::ReplayOptions().contact_timeconst;  // s
};

/// The ceiling of the simulation steps of one replay (--verify, mrac verify): control steps × steps per
/// control step. About 0.13 ms each on ASIMO (docs/cli.md): 2·10⁷ is about 45 minutes per replay, and
/// what the default --sim-timestep makes of the longest clip run allows (10⁶ control steps) at 200 Hz.
constexpr double kMaxSimulationSteps = 2e7;

/// The flags of the simulation (on run, batch and verify).
void addVerifyFlags(CLI::App* sub, VerifySettings& s);

/// True when this mrac was built with MuJoCo.
bool verifyAvailable();

/// Replays the output (and the reference, when recorded) of `result` on the robot of `robot_arg`
/// (a directory or config JSON; `urdf` overrides its URDF). Throws std::runtime_error when mrac was
/// built without MuJoCo or the simulation cannot be set up.
verify::Verification verifyClip(const std::string& robot_arg, const std::string& urdf, const Robot& robot,
                                const ClipResult& result, const VerifySettings& s, double friction);

/// One line for the terminal: "MuJoCo: filtered stands, reference tips at t = ..." (a stepping output that
/// stands after a landing: "walks the clip (N landings)")
std::string verificationLine(const verify::Verification& v);

/// What the filtered replay covered, for the terminal and the report (`verify.scope`): the seconds
/// simulated of the output, and, for a clip whose filter lost balance, that the clip past the output's
/// usable_until was not simulated.
std::string replayScope(const verify::Verification& v, const FeasibilityReport& report, double rate);

/// The filter settings of a recorded run: `margin`, `modification` and `distribution` of its
/// parameters JSON (the defaults for keys it does not have). Throws std::runtime_error on bad JSON.
FilterOptions recordedFilterOptions(const std::string& parameters_json);

/// The closed loop of the MRAC filter (`filter`, at `control_rate` Hz) on the reference of `result`
/// (reference/q, v, a; an older file without reference/a: the central difference of reference/v,
/// said in the result's note). Throws std::runtime_error when mrac was built without MuJoCo, the
/// file has no reference, or the simulation cannot be set up.
verify::ClosedLoopResult closedLoopClip(const std::string& robot_arg, const std::string& urdf, const Robot& robot,
                                        const ClipResult& result, const FilterOptions& filter, const VerifySettings& s,
                                        double control_rate, double friction);

/// One line for the terminal: "MuJoCo closed loop: stands (CoP vs modified ZMP median ... cm)".
std::string closedLoopLine(const verify::ClosedLoopResult& c);

}  // namespace mrac::tool
