// The clip's report as JSON (always written beside the HDF5, and stored in it) and the trajectory as
// JSON for small clips (docs/formats.md).
#pragma once

#include <ostream>
#include <string>

#include "mrac/pipeline/clip_report.hpp"
#include "mrac/pipeline/feasibility.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

/// The whole report document (NAME.report.json, the .h5's report attribute): the feasibility report
/// and the sections `report` holds (input, timing_s, verify, closed_loop; each only when present),
/// keys sorted, two-space indented, a final newline; invalid UTF-8 in a path written as U+FFFD.
std::string reportJson(const ClipReport& report);
/// The feasibility part alone (no input, timings nor simulations): tests and benchmarks.
std::string reportJson(const FeasibilityReport& report, const std::string& clip, const std::string& robot);

/// The "verify" section of a report (docs/formats.md): verdict, reasons and figures of each replay,
/// and `scope` (what the replays stand for, verify_clip's replayScope).
std::string verificationJson(const verify::Verification& v, const std::string& scope);

/// The "closed_loop" section of a report (docs/formats.md): the closed-loop replay's verdict, reasons,
/// figures, CoP agreement with the output and the reference ZMP, and the filter's settings.
std::string closedLoopJson(const verify::ClosedLoopResult& c);

/// The trajectory (time, q, v, a, tau, ZMPs, foot wrenches, mode) as JSON; meant for short clips.
/// Written to `o` as it goes (no document of the clip's size is built; the text is the one
/// nlohmann::json's dump of that document would give, keys sorted).
std::string trajectoryJson(const Model& model, const ClipResult& result);
void writeTrajectoryJson(std::ostream& o, const Model& model, const ClipResult& result);
/// Streamed to `path` atomically (AtomicTextFile). Throws OutputError.
void writeTrajectoryJsonFile(const std::string& path, const Model& model, const ClipResult& result);

}  // namespace mrac::formats
