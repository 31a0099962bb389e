// The rows of an output that its report page draws (issue 18: the page's memory does not grow with the
// clip). Up to kPageAllSteps steps, every row. Longer, the steps fall into kPageBuckets buckets of
// consecutive steps, and of each bucket the page keeps the first and the last step and, for each series
// it plots (ZMPs, torso, δ, preview, foot ZMPs and forces, the support's extents), the steps of its
// smallest and largest finite value and the two steps around a gap (a value turning NaN or back); the
// steps where the mode or a polygon's vertex count changes; the viewer's frames (viewerSteps) and the
// snapshots' steps (their times resolved on the whole record: defaultSnapshotTimes or the ones given).
// The plots' own decimation (first, last, smallest and largest per pixel column) then draws the same
// peaks and gaps as from every row. At most kPageBuckets · (2 + 2 · 31 + ...) rows whatever the length;
// a few thousand in practice.
//
// The same rows from a record in memory (pageRecord) and from a finished .h5 read a block at a time
// (pageRecordFromOutput): the page of `mrac run`, streamed, is the page `mrac report` rebuilds.
#pragma once

#include <string>
#include <vector>

#include "mrac/pipeline/clip_result.hpp"

namespace mrac::formats {

constexpr int kPageAllSteps = 8000;  // 40 s at 200 Hz: every row
constexpr int kPageBuckets = 1000;  // above: the steps in this many buckets (the plots are 560 px wide)

struct PageRecord {
  /// The page's tables at the kept steps: time, q, reference_q, the ZMPs, the torso poses, delta,
  /// preview, the foot ZMPs and forces, mode, the two polygons and their counts (a table the output
  /// lacks stays empty); rate, lead_in and clip_end as the output's.
  ClipResult rows;
  std::vector<int> step;  // the output's step of each row, increasing
  int steps = 0;  // the output's steps
  /// The snapshots' times (each a kept row's time) when the rows are a selection; when every row is
  /// kept, the times given (empty: the page's defaults then apply to the rows as to the record).
  std::vector<double> snapshot_times;
  bool everyRow() const { return static_cast<int>(step.size()) == steps; }
};

/// From a record in memory. `snapshot_times` (empty: the defaults) are resolved on `r` (SnapshotError
/// for a time outside it).
PageRecord pageRecord(const ClipResult& r, const std::vector<double>& snapshot_times = {});

/// From the finished output `h5` (its tables a block of rows at a time, twice: the selection, then the
/// rows kept); `scalars` gives rate, lead_in and clip_end (not in the tables); nq: q's columns. Throws
/// std::runtime_error naming the file and the dataset (ClipOutputBlocks).
PageRecord pageRecordFromOutput(const std::string& h5, const ClipResult& scalars, int nq);

}  // namespace mrac::formats
