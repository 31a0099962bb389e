// Stepping through the pipeline (issue 12 items 3 and 4, docs/stepping.md): processMotion's IK and
// filter for landmarks made in stepping mode. The footstep plan (mocap/footsteps) → the IK per phase
// (ik/stepping_ik) → the MRAC filter with each step's contact set (MracFilter::setFeet: the stance
// sole in single support, the hull of both soles in double support; the general force distribution
// for staggered feet) → the record with the stance per step and the report's stepping figures.
#pragma once

#include "mrac/ik/stepping_ik.hpp"
#include "mrac/pipeline/process.hpp"

namespace mrac {

/// Plans the footsteps of out.landmarks (whole-body landmarks with their contact schedule) and solves
/// the IK per phase into out.trajectory; returns the contact schedule per control sample and writes
/// the plan's and the IK's figures into `figures` (used set).
ik::SteppingSchedule steppingIk(const Robot& robot, ClipOutput& out, const ik::IkOptions& ik_options,
                                const ik::StepProgress& progress, FeasibilityReport::Stepping& figures);

/// The filter over a stepping reference, each step on its own support: out.result (with the stance per
/// step), out.report (its stepping figures: `figures` with the output's stance drift and support times).
/// The torso preview as options.preview asks (auto: planned when the filter without it loses balance or
/// unloads a foot), its ZMP corrections against each step's own support; no stop before a loss (the
/// output ends at the lost step). adopt: as filterTrajectory's (the reference's tables moved in).
void filterStepping(const Robot& robot, const ik::JointTrajectory& reference, const ik::SteppingSchedule& schedule,
                    const PipelineOptions& options, const FeasibilityReport::Stepping& figures, ClipOutput& out,
                    ik::JointTrajectory* adopt);

/// The largest distance of a standing sole from its target over the record's steps (forward
/// kinematics of the output q; m).
double stanceDrift(const Robot& robot, const ClipResult& result, const ik::SteppingSchedule& schedule);

}  // namespace mrac
