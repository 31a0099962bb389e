// The recorded JSON attributes of an output file read back (mrac report, mrac verify): the run's
// parameters, and what the recorded report holds beyond the per-step tables, merged into a report
// assessed from them, in a ClipReport (lib/mrac/pipeline/clip_report.hpp; the writer: report_writer.hpp;
// the schema: docs/formats.md). These files are passed around: any malformed text, type or value is
// refused (std::runtime_error) naming the file, the attribute and the field, and never echoes the raw
// bytes (nlohmann's messages quote the input).
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mrac/pipeline/clip_report.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac::formats {

/// The recorded parameters (the file's `parameters` attribute, `text`; empty: {}): a JSON object whose
/// numbers and strings report, verify and the overlay use (friction, margin, speed, rate; modification,
/// distribution, robot, urdf) are in range when present.
nlohmann::json recordedParameters(const std::string& path, const std::string& text);

/// Merges into `report.feasibility` (assessed from the tables) what the recorded report `text` (the
/// `report` attribute) holds and the tables do not: the IK figures, the task mode, where the clip lies
/// in the output, and a lost balance (the reference statistics past the lost step, the verdict stated
/// as processMotion did: a regenerated report must not turn an infeasible clip feasible). Reads into
/// `report` the recorded sections beyond the feasibility part (input, timing_s; verify and closed_loop
/// as recorded JSON text, for they hold figures the .h5 does not), each left as it is when not recorded.
void mergeRecordedReport(const std::string& path, const std::string& text, ClipReport& report);

/// The input record of the report file `report_path` (NAME.report.json), for batch to tell a finished
/// clip whose inputs are unchanged; none when the file is not a regular file of at most 64 MiB, cannot be
/// read, is malformed or has no input (the clip is then done again).
std::optional<ClipInput> recordedInput(const std::string& report_path);

/// What a batch summary row and `mrac inspect` show of a finished report (`text`: the .report.json or
/// the .h5's attribute), read leniently: these files may predate a field, so a missing or mistyped field
/// is empty, 0 or NaN. Throws std::runtime_error only when `text` is not a JSON object.
struct ReportDigest {
  std::string verdict;  // "" when not recorded
  std::vector<std::string> reasons;  // the string ones, in order
  std::string simulated;  // the PD replay's verdict of the filtered output (verify.filtered.verdict), or ""
  std::string tasks, robot;
  int steps = 0;
  // The clip's duration as replayed and how much of it the output follows (from its first frame); for
  // reports written before these were recorded, the output's duration, as far as the filter ran.
  double duration = NAN, usable = NAN;
  double reference_time_outside = NAN, max_torso_shift = NAN, peak_torque = NAN;
};
ReportDigest reportDigest(const std::string& path, const std::string& text);
/// The same from the report file `path` (a regular file of at most 64 MiB); throws std::runtime_error
/// naming the file when it cannot be read.
ReportDigest readReportDigest(const std::string& path);

}  // namespace mrac::formats
