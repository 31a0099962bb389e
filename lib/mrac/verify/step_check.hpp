// Is a replay's verdict a property of the motion or of the simulation step?
//
// On light robots the contact springs and the explicit PD make a coarse step rock a held foot (a
// Unitree G1 "slides" at 0.25 ms and stands at 0.05 ms). A verdict other than "stands" is therefore
// checked by simulating again at half the step, and again at a quarter when the two disagree:
//
//   h, h/2 agree          → the verdict at h (converged); the check is recorded
//   h, h/2 differ; h/2, h/4 agree → the verdict at h/2 (the step h was too coarse for this robot)
//   h/2, h/4 differ too   → the verdict at h/4, marked not converged
//
// A replay that would exceed `max_steps` simulation steps is not run; the check stops there (said in
// the reasons). "stands" is not rechecked: in the cases measured (docs/verify.md) a finer step only
// reduced the slip and the corner lift, so it costs a replay without changing the verdict.
#pragma once

#include <functional>

#include "mrac/verify/replay.hpp"

namespace mrac::verify {

/// `simulate(h)` replays at the step h (its options.timestep = h). `seconds` is the simulated time of
/// one replay, to count steps against `max_steps`. The result is the verdict's replay, with
/// `step_check` listing every step tried and a sentence in its reasons when the verdict depends on the step.
ReplayResult replayWithStepCheck(const std::function<ReplayResult(double)>& simulate, double timestep, double seconds,
                                 double max_steps);

}  // namespace mrac::verify
