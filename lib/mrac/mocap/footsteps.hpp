// Footstep retargeting (issue 12 item 2, the second piece of stepping): from the actor's contact
// phases (contact_phases.hpp) and the whole-body landmarks (robot scale), each foot's sole target per
// frame: fixed and flat on the ground through each stance phase (a foothold), following the actor with
// ground clearance through each swing.
//
// Per foot s and frame t, the actor's sole point at robot scale is
//   a(t) = p_ankle(t) + Rz(ψ(t)) d_s,   ψ(t) = ψ°_s + (φ_s(t) − φ_s(0)),
// p_ankle the ankle landmark (p = P + s_leg (H − H_ref): the actor's steps scaled by the leg ratio),
// d_s the robot's sole origin relative to its ankle in the ankle's yaw frame and ψ°_s the sole's yaw,
// both in the standing posture, φ_s the actor's foot heading (heel → toe, horizontal).
//   Stance phase [b, e): the foothold F = (mean of a over the phase, z = 0), yaw the circular mean of ψ:
//     the target is F for every frame of the phase (stance drift 0 by construction).
//   Swing phase [b, e) between foothold A (before; a(b) when the clip starts in swing) and B (after;
//     a(e − 1) when it ends in swing), σ = (t − b + 1) / (e − b + 1) ∈ (0, 1):
//     horizontal  a(t) + (1 − σ)(A − a(b − 1)) + σ (B − a(e))   (the actor's path, bent to start at A
//                                                                and end at B),
//     height      max(a_z(t) − ((1 − σ) a_z(b − 1) + σ a_z(e)), 4 h_c σ (1 − σ), 0)   (the actor's lift
//                                                                over the line between its ends, at
//                                                                least the clearance bump of height h_c;
//                                                                no bump for a swing cut by the clip's
//                                                                start or end, whose end is free),
//     yaw         ψ(t) + (1 − σ)(ψ_A − ψ(b − 1)) + σ (ψ_B − ψ(e)),
//   so the target is continuous where the phases meet.
// Reach: a stance frame whose foothold's ankle point (F + Rz(ψ_F)(−d_s)) is farther from the hip
// landmark than the robot's leg (thigh + shank in the standing posture) times `max_reach` is
// unreachable; the plan counts and times them per foot.
#pragma once

#include <array>
#include <vector>

#include "mrac/mocap/landmarks.hpp"
#include "mrac/robot.hpp"

namespace mrac {

struct FootstepOptions {
  double clearance = 0.04;  // h_c [m]: the least sole height at mid-swing
  double max_reach = 1.0;  // fraction of thigh + shank a stance may ask of a leg
  /// Throws std::invalid_argument naming the option (clearance ≥ 0, max_reach in (0, 1.2]).
  void validate() const;
};

struct Foothold {
  int begin = 0, end = 0;  // the stance phase's frames [begin, end)
  Vec3 p = Vec3::Zero();  // sole origin, robot world (z = 0: on the ground)
  double yaw = 0;  // sole heading [rad]
  double max_reach = 0;  // largest |hip − ankle point| over the phase / (thigh + shank)
};

struct FootPlan {
  double rate = 0;  // frames per second (the landmarks')
  std::array<std::vector<Foothold>, 2> holds;  // [right, left], in time order
  std::array<std::vector<Pose>, 2> sole;  // per frame: the sole target (flat: z up)
  std::array<std::vector<char>, 2> stance;  // per frame
  std::array<double, 2> leg_length{};  // thigh + shank of the robot [m]
  std::array<int, 2> unreachable_frames{};  // stance frames beyond max_reach
  std::array<double, 2> max_reach{};  // over the stance frames, fraction of the leg
  double min_swing_peak = 0;  // the lowest of the swings' highest sole points [m] (swings between two
                              // footholds; 0 without one)
};

/// The plan of `motion` (whole-body landmarks with their actor_contacts and actor_foot_yaw) on `robot`.
/// Throws std::invalid_argument when the motion's contact schedule or foot headings do not match its
/// frames, or for bad options.
FootPlan planFootsteps(const LandmarkMotion& motion, const Robot& robot, const FootstepOptions& options = {});

}  // namespace mrac
