// The per-clip report as one self-contained HTML page with SVG plots drawn by mrac (nothing fetched: a
// Content-Security-Policy forbids it; one inline script, the robot viewer's, robot_viewer.hpp, with
// `actor` the retargeted landmarks beside the robot): ZMP and support from above, ZMP x/y over time with the support's
// bounds (reference vs filtered: paper figs. 5, 8, 9), torso desired vs modified and the modification δ (fig. 6),
// snapshots of the robot (fig. 7), foot ZMPs (fig. 10), foot forces (fig. 11), joint limit use (position, velocity,
// torque). Every time plot marks the lead-in, the clip's end or the stop, and a loss of balance (docs/formats.md
// "Report page").
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrac/mocap/landmarks.hpp"
#include "mrac/pipeline/feasibility.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

/// With `verification` (mrac verify), the page adds the MuJoCo PD replays: verdicts, simulated CoP vs
/// ZMP for the filtered output and the reference, foot slip, pelvis error; with `closed_loop` (mrac
/// verify --mode closed-loop) the closed loop: verdict, actual vs desired-motion ZMP (paper fig. 8)
/// and actual vs modified ZMP (fig. 9), feet, torso, torques.
std::string htmlReport(const Robot& robot, const ClipResult& result, const FeasibilityReport& report,
                       const std::string& clip_name, const verify::Verification* verification = nullptr,
                       const verify::ClosedLoopResult* closed_loop = nullptr,
                       const std::vector<double>& snapshot_times = {}, const LandmarkTrack* actor = nullptr);

/// The same page written to `path` as it is made (a temporary renamed into place: AtomicTextFile).
/// Throws OutputError, and SnapshotError as htmlReport.
void writeHtmlReport(const std::string& path, const Robot& robot, const ClipResult& result,
                     const FeasibilityReport& report, const std::string& clip_name,
                     const verify::Verification* verification = nullptr,
                     const verify::ClosedLoopResult* closed_loop = nullptr,
                     const std::vector<double>& snapshot_times = {}, const LandmarkTrack* actor = nullptr);
/// The page of `mrac run`'s streamed output (issue 18): drawn from the finished `h5` (page_record.hpp:
/// its rows read a block at a time, a bounded selection kept), the same page as writeHtmlReport of the
/// record read back whole. `scalars`: the record's rate, lead_in and clip_end.
void writeHtmlReportFromOutput(const std::string& path, const Robot& robot, const std::string& h5,
                               const ClipResult& scalars, const FeasibilityReport& report, const std::string& clip_name,
                               const LandmarkTrack* actor = nullptr);
/// The report's plots as standalone SVG documents (id, SVG): zmp_top, zmp_x, zmp_y, torso_x, torso_y,
/// torso_delta_shift, torso_delta_rotation, foot_zmp_x, foot_zmp_y, foot_forces, snapshots (the robot at
/// `snapshot_times`, robot_snapshots.hpp; empty: its defaults), with a verification sim_filtered_cop_{x,y},
/// sim_reference_cop_{x,y}, sim_slip, sim_pelvis_error, and with a closed loop closed_loop_fig8_{x,y},
/// closed_loop_fig9_{x,y}, closed_loop_feet, closed_loop_torso, closed_loop_torque. Throws SnapshotError for a snapshot
/// time outside the clip (htmlReport too).
std::vector<std::pair<std::string, std::string>> reportFigures(const Robot& robot, const ClipResult& result,
                                                               const FeasibilityReport& report,
                                                               const verify::Verification* verification = nullptr,
                                                               const verify::ClosedLoopResult* closed_loop = nullptr,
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
