// The batch summary (summary.csv, summary.json, index.html: docs/formats.md "Batch"), written by
// `mrac batch` on one machine and by `mrac merge` from the shards' summaries (docs/cluster.md): one
// writer, so that both give the same files. And the partition of a library into shards.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mrac::tool {

// One row of the summary: everything but status and seconds comes from the clip's report JSON, so
// that a clip skipped as up to date gets the same row as when it was processed.
struct ClipRecord {
  std::string path, name;
  std::string status;  // done | skipped | failed | not_started
  std::string verdict;  // verdict name; empty when failed
  std::string summary;  // the first reason of the report, or the error
  std::string sim;  // MuJoCo verdict of the filtered output (--verify), else empty
  std::string tasks;  // the task mode used (whole-body | upper-body)
  std::string robot;
  int steps = 0;
  long frames = 0;  // mocap frames read in this run (throughput only)
  double seconds = 0;
  double duration = NAN, usable = NAN, reference_time_outside = NAN, max_torso_shift = NAN, peak_torque = NAN;
};

/// What the summary says besides its rows (summary.json's head).
struct SummaryHead {
  std::string robot, robot_config;
  std::string params_json, params_sha256;
  std::vector<std::string> inputs;
  nlohmann::ordered_json skipped_files = nlohmann::ordered_json::array();  // [{path, reason}]
};

/// The counts per status and verdict (summary.json "counts").
struct SummaryCounts {
  size_t clips = 0, done = 0, up_to_date = 0, failed = 0, not_started = 0;
  std::map<std::string, size_t> verdicts;  // feasible_as_is, feasible_after_filtering, infeasible, failed
};
SummaryCounts countRecords(const std::vector<ClipRecord>& records);

/// summary.json's document, summary.csv's text, index.html's page (titled "mrac batch: OUT").
nlohmann::ordered_json summaryJson(const SummaryHead& head, const std::vector<ClipRecord>& records);
std::string summaryCsv(const std::vector<ClipRecord>& records);
std::string summaryIndex(const std::vector<ClipRecord>& records, const std::string& out);

/// Writes DIR/summary.csv, summary.json and index.html (titled after `out`, the batch's --out as given),
/// each atomically; throws OutputError.
void writeSummaryFiles(const std::string& dir, const std::string& out, const SummaryHead& head,
                       const std::vector<ClipRecord>& records);

/// The head and rows of a summary.json document (or a shard's); throws std::runtime_error naming
/// `source` and the field when one is missing or of another type.
SummaryHead summaryHeadFromJson(const nlohmann::ordered_json& j, const std::string& source);
std::vector<ClipRecord> recordsFromJson(const nlohmann::ordered_json& clips, const std::string& source);

/// A shard of a batch: K of N (1 ≤ K ≤ N).
struct Shard {
  int k = 1, n = 1;
};
/// "K/N"; throws std::invalid_argument saying what is expected.
Shard parseShard(const std::string& text);
/// The shard (1..n) a clip belongs to: from the SHA-256 of its key (its path relative to the folder
/// given, or the path as listed), so that adding or removing other clips moves no clip.
int shardOfClip(const std::string& key, int n);
/// OUT/summary.shard-K-of-N.json.
std::string shardSummaryName(const Shard& s);

}  // namespace mrac::tool
