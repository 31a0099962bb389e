// Snapshots of the robot (the paper's fig. 7): a strip of stick figures drawn from the forward
// kinematics of the recorded q, one column per time, one row per view, as one SVG.
//
// Each figure: every body's joint origin joined to its parent's (data.oMi after forwardKinematics),
// the task frames (head, hands, ...) joined to their body, the soles as polygons (the config's sole
// polygon placed by the sole frame), the collision capsules as thick translucent strokes of their
// diameter. The filtered output is drawn dark over the unfiltered reference (ClipResult::reference_q)
// in a lighter colour, so the torso modification shows as the gap between the two.
//
// Views are orthographic, in world axes, z up:
//   side  (x–z): seen from the robot's right (from −y), x to the right;
//   front (y–z): seen from the front (from +x), y to the right (the robot's left hand on the right).
// Every panel has the same scale (a scale bar in the corner); horizontally each panel is centred on
// the mid-point of the soles at the first step (so drift of the feet would show), vertically on
// the ground, the height of the soles at the first step (a line under each figure).
//
// The SVG marks what tests and readers may look for: each figure is a <g class="snapshot"> with
// data-view ("side"/"front"), data-t (the step's time, s) and data-which ("output"/"reference");
// each task frame's point is a <circle data-frame="NAME"> at its projected origin; the scale bar is
// <line class="scalebar" data-metres="L">.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/robot.hpp"

namespace mrac::formats {

enum class SnapshotView { Side, Front };

struct SnapshotOptions {
  std::vector<double> times;  // s, on the output's time axis (r.time); empty: defaultSnapshotTimes(r)
  std::vector<SnapshotView> views = {SnapshotView::Side, SnapshotView::Front};  // one row each
  bool reference = true;  // overlay the reference q when recorded
  bool capsules = true;  // draw the collision capsules
  double pixels_per_metre = 0;  // 0: the tallest figure is about 230 px high
};

/// A snapshot time outside the clip, or a malformed time list.
class SnapshotError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// `count` times around the largest torso modification: evenly spaced over the filter's
/// modification and synchronisation episode that contains the largest torso shift (|delta| in x, y),
/// widened by a tenth of its length (at least 0.25 s) on each side, within the clip. When the filter
/// never moved the torso: evenly spaced over the clip after the lead-in. Each time is a step's time.
std::vector<double> defaultSnapshotTimes(const ClipResult& r, int count = 8);

/// defaultSnapshotTimes' statistics of a record gathered a row at a time (issue 18: the page of a long
/// output finds them in one pass over its .h5): the largest horizontal torso shift and the modification
/// and synchronisation episode around it.
class SnapshotSpan {
 public:
  /// The next row (from the first): its time; the torso shift δx, δy (has_delta false: none recorded);
  /// the mode (has_mode false: none recorded).
  void add(double t, bool has_delta, double dx, double dy, bool has_mode, double mode);
  /// `count` times at the nearest steps of `r` (its time column, every step; and lead_in), as
  /// defaultSnapshotTimes of the record the rows came from.
  std::vector<double> times(const ClipResult& r, int count = 8) const;

 private:
  int rows_ = 0, k_max_ = -1;
  double best_ = 0, t_ks_ = 0, t_ke_ = 0, run_start_t_ = 0;
  bool prev_nonzero_ = false, extending_ = false;
};

/// The step of `r` nearest to time t (the snapshots' rule). Throws SnapshotError for a time outside the
/// recorded steps (more than half a step before the first or after the last) or an empty record.
int nearestRecordedStep(const ClipResult& r, double t);

/// "26,26.25,26.5" (a list) or "26:29.5:8" (T0:T1:N, N evenly spaced times from T0 to T1), at most
/// `max_count` times (`why`: the reason, in the message of a spec past it).
/// Throws SnapshotError saying what is wrong.
std::vector<double> parseSnapshotTimes(const std::string& spec, int max_count, const std::string& why);

/// Throws SnapshotError when a time is outside the recorded steps of `r` (see robotSnapshotsSvg).
void checkSnapshotTimes(const ClipResult& r, const std::vector<double>& times);

/// The strip as an inline <svg class="plot" id="snapshots"> (standalone with svg::standalone).
/// Each time is drawn at the nearest recorded step. Throws SnapshotError for a time outside the
/// recorded steps (more than half a step before the first or after the last) or an empty result,
/// std::invalid_argument for a result whose q does not fit the robot.
std::string robotSnapshotsSvg(const Robot& robot, const ClipResult& r, const SnapshotOptions& options = {});

}  // namespace mrac::formats
