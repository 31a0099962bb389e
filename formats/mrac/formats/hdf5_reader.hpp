// Reads back an mrac clip output (hdf5_writer.hpp): the per-step tables and the root attributes.
#pragma once

#include <map>
#include <memory>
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
  bool has_link_poses = false;  // links/ is in the file (readLinkPoses reads it)
};

/// Throws std::runtime_error naming the file and the missing or malformed dataset.
ClipFile readClipOutput(const std::string& path);

/// links/ of an output (docs/formats.md): B link names, each step's world positions (T x 3B: x y z per
/// link) and orientations (T x 4B: w x y z per link). Read on its own (readClipOutput leaves it: 7 B
/// doubles a step that only a few readers need). Throws std::runtime_error naming the file and the
/// missing or malformed dataset (a file written before link poses were recorded has none).
struct LinkPoses {
  std::vector<std::string> names;
  Table position, orientation;
};
LinkPoses readLinkPoses(const std::string& path);

/// The per-step tables of an output read a block of rows at a time (issue 18: robot.csv written from
/// the finished .h5 instead of a record held whole). Each table's shape is checked when it is first
/// read (its columns as expected, as many rows as `time`). Throws std::runtime_error naming the file
/// and the dataset.
class ClipOutputBlocks {
 public:
  explicit ClipOutputBlocks(const std::string& path);
  ~ClipOutputBlocks();
  ClipOutputBlocks(const ClipOutputBlocks&) = delete;
  ClipOutputBlocks& operator=(const ClipOutputBlocks&) = delete;
  /// The rows of `time`.
  int steps() const;
  /// Whether dataset `name` ("torso/preview") is in the file.
  bool has(const std::string& name) const;
  /// Rows [first, first + n) of dataset `name`, `cols` columns, into t (n rows).
  void read(const std::string& name, int cols, int first, int n, Table& t) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrac::formats
