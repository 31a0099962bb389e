// An output file taken up again (mrac report, mrac verify): its robot, its report rebuilt from the
// per-step tables, and the outputs rewritten atomically.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/pipeline/clip_report.hpp"

namespace mrac::tool {

struct ReopenedClip {
  std::string path;  // the .h5
  formats::ClipFile file;
  nlohmann::json params;  // the recorded parameters
  std::string robot_arg, urdf;  // the robot it was (or is now) judged with
  Robot robot;
  // Assessed again from the tables, with the recorded IK figures, task mode and lost balance merged in
  // and the recorded input, timings, verify and closed_loop sections kept (formats/report_reader).
  ClipReport report;

  std::string attr(const char* key) const;
};

/// The recorded parameters of `file` (read from `path`): a JSON object (empty when not recorded) whose
/// numbers and strings report, verify and the overlay use are in range. Throws std::runtime_error naming
/// the file, the attribute and the field (never echoing the raw bytes, as nlohmann's messages do).
nlohmann::json recordedParameters(const std::string& path, const formats::ClipFile& file);

/// Reads `path` and rebuilds its report. `robot` (optional) replaces the recorded robot config,
/// `friction` > 0 the recorded friction coefficient. Throws std::runtime_error naming the file.
ReopenedClip reopenClip(const std::string& path, const std::string& robot = "", double friction = 0);

/// The report part of reopenClip, for a clip whose `path`, `file`, `robot_arg` and `robot` are set:
/// parses the recorded parameters and report (malformed JSON, types or values refused naming the
/// file, the attribute and the field), checks the robot matches the tables, assesses the tables and
/// carries over what they do not hold (IK figures, task mode, a lost balance).
void rebuildReport(ReopenedClip& c, double friction = 0);

/// Rewrites the report JSON and HTML next to the .h5 (and the .h5 itself when `rewrite_h5`, to store
/// a new verification), each atomically. `snapshot_times`: the page's robot snapshots (empty: defaults).
void rewriteOutputs(const ReopenedClip& c, bool rewrite_h5, const std::vector<double>& snapshot_times = {});

}  // namespace mrac::tool
