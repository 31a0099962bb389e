// The per-clip report as one document (NAME.report.json, and the .h5's report attribute; the schema:
// docs/formats.md): the feasibility report and what the run recorded beside it. Plain data: the tool
// fills it, formats/report_writer writes it and formats/report_reader reads a recorded one back.
#pragma once

#include <optional>
#include <string>

#include "mrac/pipeline/feasibility.hpp"

namespace mrac {

/// What the clip was made from ("input"): batch redoes a clip whose inputs changed since.
struct ClipInput {
  std::string clip;  // the clip's path as given
  std::string clip_sha256;
  std::string parameters_json;  // the run's settings, a JSON object's text ("": none recorded)
  std::string parameters_sha256;
  // An AMC clip's skeleton, a second input: the ASF's resolved path and its SHA-256 ("": not an AMC clip).
  std::string asf, asf_sha256;
};

/// Wall-clock seconds of the run's stages ("timing_s"); they vary from run to run.
struct ClipTimings {
  double retarget = 0, ik = 0, filter = 0;
  std::optional<double> verify;  // the PD replays, when the run verified the clip
};

struct ClipReport {
  FeasibilityReport feasibility;
  std::string clip, robot;  // the clip's path as given, the robot's name
  std::optional<ClipInput> input;  // absent in reports written without it (the writer's tests, older files)
  std::optional<ClipTimings> timing;
  // The simulations' sections ("verify", with its "scope"; "closed_loop") as JSON text, "" when absent.
  // Text, not figures: they hold figures the .h5 does not store, so a reopened file keeps them as
  // recorded (formats/report_reader), and a simulation just run is written by formats/report_writer
  // (verificationJson, closedLoopJson); the report writer emits them as they are.
  std::string verify_json, closed_loop_json;
};

}  // namespace mrac
