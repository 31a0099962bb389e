// The per-clip report as one self-contained HTML page with SVG plots drawn by mrac (no script, no
// network): ZMP and support from above, ZMP x/y over time (reference vs filtered: paper figs. 5, 8, 9),
// torso desired vs modified (fig. 6), snapshots of the robot (fig. 7), foot ZMPs (fig. 10), foot forces
// (fig. 11), joint limit use.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrac/pipeline/feasibility.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

/// With `verification` (mrac verify), the page adds the MuJoCo replays: verdicts, simulated CoP vs
/// ZMP for the filtered output and the reference (paper figs. 8, 9), foot slip, pelvis error.
std::string htmlReport(const Robot& robot, const ClipResult& result, const FeasibilityReport& report,
                       const std::string& clip_name, const verify::Verification* verification = nullptr);
/// The same with the times of the snapshot strip chosen (s on the output's time axis; empty: the
/// defaults of robot_snapshots.hpp). Throws SnapshotError for a time outside the clip.
std::string htmlReport(const Robot& robot, const ClipResult& result, const FeasibilityReport& report,
                       const std::string& clip_name, const verify::Verification* verification,
                       const std::vector<double>& snapshot_times);

/// The report's plots as standalone SVG documents (id, SVG): zmp_top, zmp_x, zmp_y, torso_x, torso_y,
/// foot_zmp_x, foot_zmp_y, foot_forces, and with a verification sim_filtered_cop_{x,y},
/// sim_reference_cop_{x,y}, sim_slip, sim_pelvis_error; snapshots (the robot at `snapshot_times`,
/// robot_snapshots.hpp).
std::vector<std::pair<std::string, std::string>> reportFigures(const Robot& robot, const ClipResult& result,
                                                               const FeasibilityReport& report,
                                                               const verify::Verification* verification = nullptr,
                                                               const std::vector<double>& snapshot_times = {});

/// One standalone SVG line plot of several series (e.g. the ZMP of one clip at several speeds).
struct OverlaySeries {
  std::string name;
  std::vector<double> x, y;
  bool dashed = false;
};
std::string overlayFigure(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                          const std::vector<OverlaySeries>& series);

/// One entry of a batch index page.
struct IndexEntry {
  std::string clip, report_href;
  Verdict verdict = Verdict::FeasibleAsIs;
  std::string summary;  // one line
  bool failed = false;  // the clip could not be processed (summary says why)
};
/// The batch index: every clip, sorted by verdict (failed first, then infeasible, ...).
std::string htmlIndex(std::vector<IndexEntry> entries, const std::string& title);

}  // namespace mrac::formats
