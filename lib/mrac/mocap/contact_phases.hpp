// Contact phases of the actor's feet from the mocap (issue 12 item 1, docs/mocap.md "Contact phases"):
// when each foot stands on the ground and when it swings, the first input of stepping.
//
// Each foot is seen through two points per frame, the heel (the ankle joint) and the toe (of the
// skeleton's joints below the ankle, the one farthest from it in the rest pose: a toe joint or end
// site), in the normalised human world (z up, metres). Per point:
//   h(f) = z(f) − g(f), g(f) = the point's own ground level under it: min(the lowest z within ±W of f,
//          g_clip + D), g_clip the 5th percentile of z over the clip (a mocap floor is not at z = 0 and
//          may slope, CMU 07_05's by 5 cm over its 4 m walk; the heel joint stands centimetres above it;
//          a foot held up for longer than W is not standing on air);
//   s(f) = horizontal speed, central difference over ±k frames (k = round(0.02 s · rate), ≥ 1).
// A swinging foot lands when one of its points is low and slow (h < h_land and s < s_land); a foot
// in stance lifts off when both points are high or fast (h > h_lift or s > s_lift): the gap between
// the two thresholds is the hysteresis that keeps mocap jitter from flickering the state. The first
// frame starts in stance when a point is low and slow there.
// Then minimum durations: while a phase (not touching the clip's ends) is shorter than its minimum
// (stance T_stance, swing T_swing), the shortest such phase is merged into its neighbours. What is
// left is the schedule: alternating stance and swing phases covering every frame.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mrac/spatial.hpp"

namespace mrac {

struct ContactOptions {
  double land_height = 0.03, lift_height = 0.05;  // h_land < h_lift [m above the point's ground level]
  double land_speed = 0.3, lift_speed = 0.6;  // s_land < s_lift [m/s, horizontal]
  double min_stance = 0.1, min_swing = 0.1;  // T_stance, T_swing [s]
  double ground_quantile = 0.05;  // g_clip: this quantile of the point's height over the clip
  double ground_window = 1.0;  // W [s]
  double ground_slope = 0.10;  // D [m]: how far the local ground may rise above g_clip
  /// Throws std::invalid_argument naming the option: thresholds positive and finite, land below lift,
  /// durations non-negative, the quantile in [0, 1), W positive, D non-negative.
  void validate() const;
};

/// One foot's two points over the clip (one entry per frame, normalised human world: z up, metres).
struct FootTrack {
  std::vector<Vec3> heel, toe;
};

/// A run of frames [begin, end) in one state.
struct ContactPhase {
  int begin = 0, end = 0;
  bool stance = true;
};

struct ContactSchedule {
  double rate = 0;  // frames per second
  int frames = 0;
  std::array<std::vector<ContactPhase>, 2> phases;  // [right, left]: alternating, covering [0, frames)
  std::array<double, 2> ground{};  // g_clip of each foot's heel [m]
  /// Whether `foot` (0 right, 1 left) stands at `frame` (binary search of the phases).
  bool stance(int foot, int frame) const;
  /// Swing phases of `foot` (each a step, the last one possibly cut by the clip's end).
  int steps(int foot) const;
  /// Frames during which neither foot stands (running, jumping).
  int flightFrames() const;
  /// Those frames as runs [begin, end) (flight phases: each leap of a run, each jump), in order.
  std::vector<ContactPhase> flightPhases() const;
};

/// The schedule of both feet ([right, left], the same frame count each). Throws std::invalid_argument
/// for tracks of different lengths, a non-positive rate, or bad options.
ContactSchedule detectContacts(const std::array<FootTrack, 2>& feet, double rate, const ContactOptions& options = {});

/// One sentence for reports: "the actor takes 7 steps with the right foot and 6 with the left, 0.62 s
/// with both feet off the ground" (the flight only when there is some) or "the actor's feet stay on the
/// ground".
std::string contactSummary(const ContactSchedule& schedule);

}  // namespace mrac
