// Reads back an mrac clip output (hdf5_writer.hpp): the per-step tables and the root attributes.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

struct ClipFile {
  ClipResult result;
  std::map<std::string, std::string> attributes;  // string attributes of the root group
  /// verify/ when the file was verified: the series, verdicts, reasons and CoP agreement (the other
  /// summary figures are in the report JSON).
  std::optional<verify::Verification> verification;
  /// verify/closed_loop when the file was verified in closed loop (mrac verify --mode closed-loop).
  std::optional<verify::ClosedLoopResult> closed_loop;
};

/// Throws std::runtime_error naming the file and the missing or malformed dataset.
ClipFile readClipOutput(const std::string& path);

}  // namespace mrac::formats
