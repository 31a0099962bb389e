// The recorded JSON attributes of an output file read back (mrac report, mrac verify): the run's
// parameters, and what the recorded report holds beyond the per-step tables, merged into a report
// assessed from them (the writer: report_writer.hpp; the schema: docs/formats.md). These files are
// passed around: any malformed text, type or value is refused (std::runtime_error) naming the file,
// the attribute and the field, and never echoes the raw bytes (nlohmann's messages quote the input).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "mrac/pipeline/feasibility.hpp"

namespace mrac::formats {

/// The recorded parameters (the file's `parameters` attribute, `text`; empty: {}): a JSON object whose
/// numbers and strings report, verify and the overlay use (friction, margin, speed, rate; modification,
/// distribution, robot, urdf) are in range when present.
nlohmann::json recordedParameters(const std::string& path, const std::string& text);

/// Merges into `rep` (assessed from the tables) what the recorded report `text` (the `report`
/// attribute) holds and the tables do not: the IK figures, the task mode, where the clip lies in the
/// output, and a lost balance (the reference statistics past the lost step, the verdict stated as
/// processMotion did: a regenerated report must not turn an infeasible clip feasible). Returns the
/// recorded report, whose other sections (input, verify, closed_loop, timing_s) the caller carries over.
nlohmann::json mergeRecordedReport(const std::string& path, const std::string& text, FeasibilityReport& rep);

}  // namespace mrac::formats
