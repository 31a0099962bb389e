// IK per contact phase (issue 12 item 3, docs/stepping.md): a walking clip → a whole-body joint
// trajectory whose stance soles stay at their footholds, flat, and whose swing soles follow the
// planned swings (mocap/footsteps.hpp), the torso placed from the actor's pelvis.
//
// Per control sample k (t_k = k Δt, the clip's frame f(t) = (t − T_lead) · rate, held before and after):
//   1. Sole targets: a sample stands when both plan frames around f(t) stand, and a standing sample's
//      target is its foothold exactly, at rest (stance drift 0 by construction). A swing between two
//      footholds A and B goes from rest to rest, C² with the stances around it: minimum jerk from A to
//      B (position and yaw) plus a vertical bump H·64σ³(1 − σ)³, H the plan's swing height over the line
//      A–B (stepping_ik.cpp). A swing cut by the clip's start or end: the plan's sole pose interpolated
//      at f(t), smoothed with solve_ik's B-spline kernel (pose, twist and classical acceleration). Before
//      the clip (the lead-in) and after it (lead-out, hold) both feet stand: a foot that swings at the
//      clip's first (last) frame stands on that swing's foothold when the swing is shorter than
//      min_end_swing (it is not stepped), else on the ground below that frame's target (the swing then
//      starts or ends there). A flight of at most max_flight_bridge
//      (both feet off for a few frames between a lift-off and a landing: the contact thresholds'
//      hysteresis on a walk) is bridged: the foot that lifted stands on until the other lands.
//   2. Start: the standing posture carried onto the frame-0 sole targets (base moved by the feet
//      frame's shift and yaw, legs by leg IK): the lead-in blends from there.
//   3. Torso target: the pelvis landmark (as the base link's pose), roll and pitch soft-limited to
//      ±max_tilt; then its position brought into the legs' reach of both sole targets:
//        p ∈ ∩_s Ball(a_s − R h_s, r_s),  a_s the ankle point of sole target s, h_s the hip in the base,
//        r_s = √(l₁² + l₂² + 2 l₁ l₂ cos θ_min) (thigh l₁, shank l₂ standing; θ_min the least knee bend),
//      the nearest such point to the target (Dykstra's alternating projections: the torso lowered or
//      brought in only as far as reach needs). The samples where it moved are counted (lowered).
//   4. Smoothing of [p_B, ψθφ, upper-body joints] as solve_ik (the first 0.1 s blended from the start
//      posture exactly, so the trajectory starts at rest); the upper-body joints from the CCLIK run on the
//      same landmarks (its tasks are relative to the pelvis landmark: they do not depend on where its
//      own base is; its leg capsules are not ours).
//   5. Legs: DoubleSupport with the soles set to this sample's targets (exact leg IK for 6-DoF legs; the
//      weighted base compromise for fewer), q̇ and q̈ with the soles' twists and accelerations (zero for
//      a stance sole): the stance legs agree with fixed feet exactly, the swing legs with the swing.
//   No return to standing: the clip ends where its last footholds are (lead-out to rest, then the hold).
#pragma once

#include <array>
#include <vector>

#include "mrac/ik/solve_ik.hpp"
#include "mrac/mocap/footsteps.hpp"

namespace mrac::ik {

struct SteppingOptions {
  double min_knee_bend = 0.3;  // θ_min [rad]: the knee bend at the reach limit of the torso placement
  double min_end_swing = 0.25;  // [s]: a swing cut by the clip's start or end and shorter than this is
                                // not stepped (the foot stands on that swing's foothold throughout)
  double max_flight_bridge = 0.15;  // [s]: a flight this short (a walk's, seen by the contact thresholds'
                                    // hysteresis) is bridged, the foot that lifted standing on
  /// Throws std::invalid_argument naming the option (min_knee_bend in [0, 1.5)).
  void validate() const;
};

/// The contact schedule of a stepping trajectory, per control sample: what the filter's support is.
struct SteppingSchedule {
  double rate = 0;  // Hz (the trajectory's)
  std::array<std::vector<char>, 2> stance;  // [right, left] per sample
  std::array<std::vector<Pose>, 2> sole;  // sole targets (world)
  std::array<std::vector<Vec6>, 2> sole_velocity, sole_acceleration;  // [ω; ṗ], [ω̇; p̈] world (0 in stance)
  int lowered = 0;  // samples where reach moved the torso target
  double max_lowering = 0;  // m: the largest such move
  double max_stance_error = 0;  // m: the stance soles' largest position error in the output
  int unreachable = 0;  // samples whose legs missed a sole target by more than 1 mm
  int bridged = 0;  // short flights bridged (SteppingOptions::max_flight_bridge)
  int size() const { return static_cast<int>(stance[0].size()); }
};

/// The stepping trajectory of `motion` (whole-body landmarks) with the footstep plan `plan` (made from
/// the same motion). Throws std::invalid_argument for bad options or a plan of another length.
JointTrajectory solveSteppingIk(const Robot& robot, const LandmarkMotion& motion, const FootPlan& plan,
                                const IkOptions& options, const SteppingOptions& stepping, SteppingSchedule& schedule,
                                const StepProgress& progress = {});

}  // namespace mrac::ik
