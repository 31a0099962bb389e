// Batch summaries compared timings aside (tests of `mrac batch --shard`, `mrac merge`, the Slurm jobs):
// summary.csv without its seconds column, summary.json without the clips' seconds.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"  // csvRows, fileText

namespace mrac::test {

/// summary.csv's rows without the "seconds" column.
inline std::vector<std::vector<std::string>> csvWithoutSeconds(const std::filesystem::path& csv) {
  auto rows = csvRows(fileText(csv));
  if (rows.empty()) return rows;
  const auto& head = rows.front();
  const auto col = std::find(head.begin(), head.end(), "seconds") - head.begin();
  for (auto& r : rows)
    if (static_cast<size_t>(col) < r.size()) r.erase(r.begin() + col);
  return rows;
}

/// summary.json without the clips' "seconds".
inline nlohmann::ordered_json jsonWithoutSeconds(const std::filesystem::path& p) {
  std::ifstream in(p);
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(in);
  for (auto& c : j["clips"]) c.erase("seconds");
  return j;
}

/// Rows of a resumed batch as if every clip had been processed in this run: a clip done before an
/// interruption is "skipped" (up to date) in the run that resumes, "done" in one uninterrupted run.
inline std::vector<std::vector<std::string>> asIfAllDone(std::vector<std::vector<std::string>> rows) {
  if (rows.empty()) return rows;
  const auto& head = rows.front();
  const size_t col = static_cast<size_t>(std::find(head.begin(), head.end(), "status") - head.begin());
  for (size_t i = 1; i < rows.size(); ++i)
    if (col < rows[i].size() && rows[i][col] == "skipped") rows[i][col] = "done";
  return rows;
}
inline nlohmann::ordered_json asIfAllDone(nlohmann::ordered_json j) {
  for (auto& c : j["clips"])
    if (c["status"] == "skipped") c["status"] = "done";
  auto& n = j["counts"];
  n["done"] = n["done"].get<size_t>() + n["up_to_date"].get<size_t>();
  n["up_to_date"] = 0;
  return j;
}

/// A file's bytes with every `from` replaced by `to` (index pages titled after their --out).
inline std::string textReplacing(const std::filesystem::path& p, const std::string& from, const std::string& to) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  for (size_t at = 0; !from.empty() && (at = s.find(from, at)) != std::string::npos; at += to.size())
    s.replace(at, from.size(), to);
  return s;
}

}  // namespace mrac::test
