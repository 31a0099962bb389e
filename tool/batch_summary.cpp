#include "batch_summary.hpp"

#include <cctype>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/sha256.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {

Verdict parseVerdict(const std::string& v) {
  return v == "infeasible"                 ? Verdict::Infeasible
         : v == "feasible_after_filtering" ? Verdict::FeasibleAfterFiltering
                                           : Verdict::FeasibleAsIs;
}

// RFC 4180: a field with a comma, a quote or a line break is quoted, its quotes doubled.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string csvNumber(double x) {
  if (!std::isfinite(x)) return "";
  std::ostringstream o;
  o << x;
  return o.str();
}

ordered_json jsonNumber(double x) { return std::isfinite(x) ? ordered_json(x) : ordered_json(nullptr); }

// A relative URL of a file name: every byte but the unreserved ones percent-encoded (RFC 3986).
std::string urlEncode(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char ch : s) {
    if (std::isalnum(ch) || ch == '-' || ch == '.' || ch == '_' || ch == '~') {
      out += static_cast<char>(ch);
    } else {
      out += '%';
      out += hex[ch >> 4];
      out += hex[ch & 15];
    }
  }
  return out;
}

bool isOk(const ClipRecord& r) { return r.status == "done" || r.status == "skipped"; }

// A field of a summary: its value, or a message naming the file and the field.
const ordered_json& field(const ordered_json& j, const char* key, json::value_t type, const std::string& source) {
  auto it = j.find(key);
  const bool number = type == json::value_t::number_float;
  if (it == j.end() || !(it->type() == type || (number && it->is_number())))
    throw std::runtime_error(source + ": expected the field '" + key + "' (" +
                             (number                          ? "a number"
                              : type == json::value_t::string ? "a string"
                              : type == json::value_t::array  ? "an array"
                              : type == json::value_t::object ? "an object"
                                                              : "a whole number") +
                             ")");
  return *it;
}

double numberOrNan(const ordered_json& row, const char* key, const std::string& source) {
  auto it = row.find(key);
  if (it == row.end()) throw std::runtime_error(source + ": expected the field '" + std::string(key) + "'");
  if (it->is_null()) return NAN;
  if (!it->is_number()) throw std::runtime_error(source + ": expected a number or null in '" + key + "'");
  return it->get<double>();
}

}  // namespace

SummaryCounts countRecords(const std::vector<ClipRecord>& records) {
  SummaryCounts c;
  c.verdicts = {{"feasible_as_is", 0}, {"feasible_after_filtering", 0}, {"infeasible", 0}, {"failed", 0}};
  c.clips = records.size();
  for (const auto& r : records) {
    if (r.status == "not_started") {
      ++c.not_started;
      continue;
    }
    ++c.verdicts[r.status == "failed" || r.verdict.empty() ? "failed" : r.verdict];
    if (r.status == "skipped") ++c.up_to_date;
    if (r.status == "failed") ++c.failed;
  }
  c.done = c.clips - c.up_to_date - c.failed - c.not_started;
  return c;
}

ordered_json summaryJson(const SummaryHead& head, const std::vector<ClipRecord>& records) {
  ordered_json rows = ordered_json::array();
  for (const auto& r : records) {
    const bool ok = isOk(r);
    rows.push_back({{"name", r.name},
                    {"clip", r.path},
                    {"status", r.status},
                    {"verdict", r.verdict},
                    {"sim_verdict", r.sim},
                    {"tasks", r.tasks},
                    {"robot", r.robot},
                    {"steps", ok ? ordered_json(r.steps) : ordered_json(nullptr)},
                    {"duration_s", jsonNumber(r.duration)},
                    {"usable_s", jsonNumber(r.usable)},
                    {"seconds", r.seconds},
                    {"reference_time_outside_s", jsonNumber(r.reference_time_outside)},
                    {"max_torso_shift_m", jsonNumber(r.max_torso_shift)},
                    {"peak_torque_use", jsonNumber(r.peak_torque)},
                    {"summary", r.summary}});
  }
  const SummaryCounts c = countRecords(records);
  return {{"mrac_version", MRAC_VERSION},
          {"robot", head.robot},
          {"robot_config", head.robot_config},
          {"parameters", ordered_json::parse(head.params_json)},
          {"parameters_sha256", head.params_sha256},
          {"inputs", head.inputs},
          {"counts",
           {{"clips", c.clips},
            {"done", c.done},
            {"up_to_date", c.up_to_date},
            {"failed", c.failed},
            {"not_started", c.not_started},
            {"verdicts", c.verdicts},
            {"skipped_files", head.skipped_files.size()}}},
          {"skipped_files", head.skipped_files},
          {"clips", rows}};
}

std::string summaryCsv(const std::vector<ClipRecord>& records) {
  std::ostringstream csv;
  csv << "name,clip,status,verdict,sim_verdict,tasks,robot,steps,duration_s,usable_s,seconds,reference_time_outside_s,"
         "max_torso_shift_m,peak_torque_use,summary\n";
  for (const auto& r : records) {
    const bool ok = isOk(r);
    csv << csvField(r.name) << "," << csvField(r.path) << "," << r.status << "," << r.verdict << "," << r.sim << ","
        << r.tasks << "," << csvField(r.robot) << "," << (ok ? std::to_string(r.steps) : "") << ","
        << csvNumber(r.duration) << "," << csvNumber(r.usable) << "," << r.seconds << ","
        << csvNumber(r.reference_time_outside) << "," << csvNumber(r.max_torso_shift) << "," << csvNumber(r.peak_torque)
        << "," << csvField(r.summary) << "\n";
  }
  return csv.str();
}

std::string summaryIndex(const std::vector<ClipRecord>& records, const std::string& out) {
  std::vector<formats::IndexEntry> index;
  for (const auto& r : records) {
    const bool ok = isOk(r);
    index.push_back({r.name, ok ? urlEncode(r.name + ".html") : "", parseVerdict(r.verdict), r.summary, !ok});
  }
  return formats::htmlIndex(index, "mrac batch: " + out);
}

void writeSummaryFiles(const std::string& dir, const std::string& out, const SummaryHead& head,
                       const std::vector<ClipRecord>& records) {
  formats::writeFileAtomic((fs::path(dir) / "summary.csv").string(), summaryCsv(records));
  formats::writeFileAtomic(
      (fs::path(dir) / "summary.json").string(),
      summaryJson(head, records).dump(2, ' ', false, ordered_json::error_handler_t::replace) + "\n");
  formats::writeFileAtomic((fs::path(dir) / "index.html").string(), summaryIndex(records, out));
}

SummaryHead summaryHeadFromJson(const ordered_json& j, const std::string& source) {
  if (!j.is_object()) throw std::runtime_error(source + ": expected a JSON object (a batch summary)");
  SummaryHead h;
  h.robot = field(j, "robot", json::value_t::string, source).get<std::string>();
  h.robot_config = field(j, "robot_config", json::value_t::string, source).get<std::string>();
  h.params_json =
      field(j, "parameters", json::value_t::object, source).dump(-1, ' ', false, json::error_handler_t::replace);
  h.params_sha256 = field(j, "parameters_sha256", json::value_t::string, source).get<std::string>();
  for (const auto& in : field(j, "inputs", json::value_t::array, source)) {
    if (!in.is_string()) throw std::runtime_error(source + ": expected strings in 'inputs'");
    h.inputs.push_back(in.get<std::string>());
  }
  h.skipped_files = ordered_json::parse(field(j, "skipped_files", json::value_t::array, source).dump());
  return h;
}

std::vector<ClipRecord> recordsFromJson(const ordered_json& clips, const std::string& source) {
  if (!clips.is_array()) throw std::runtime_error(source + ": expected the array 'clips'");
  std::vector<ClipRecord> out;
  for (const ordered_json& row : clips) {
    if (!row.is_object()) throw std::runtime_error(source + ": expected an object per clip in 'clips'");
    const std::string where = source + ": clip " + std::to_string(out.size() + 1);
    ClipRecord r;
    r.name = field(row, "name", json::value_t::string, where).get<std::string>();
    r.path = field(row, "clip", json::value_t::string, where).get<std::string>();
    r.status = field(row, "status", json::value_t::string, where).get<std::string>();
    r.verdict = field(row, "verdict", json::value_t::string, where).get<std::string>();
    r.sim = field(row, "sim_verdict", json::value_t::string, where).get<std::string>();
    r.tasks = field(row, "tasks", json::value_t::string, where).get<std::string>();
    r.robot = field(row, "robot", json::value_t::string, where).get<std::string>();
    r.summary = field(row, "summary", json::value_t::string, where).get<std::string>();
    const auto steps = row.find("steps");
    r.steps = steps != row.end() && steps->is_number_integer() ? steps->get<int>() : 0;
    r.seconds = field(row, "seconds", json::value_t::number_float, where).get<double>();
    r.duration = numberOrNan(row, "duration_s", where);
    r.usable = numberOrNan(row, "usable_s", where);
    r.reference_time_outside = numberOrNan(row, "reference_time_outside_s", where);
    r.max_torso_shift = numberOrNan(row, "max_torso_shift_m", where);
    r.peak_torque = numberOrNan(row, "peak_torque_use", where);
    out.push_back(std::move(r));
  }
  return out;
}

Shard parseShard(const std::string& text) {
  const size_t slash = text.find('/');
  auto whole = [](const std::string& s, int& v) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos) return false;
    v = std::stoi(s);
    return true;
  };
  Shard s;
  if (slash == std::string::npos || !whole(text.substr(0, slash), s.k) || !whole(text.substr(slash + 1), s.n) ||
      s.n < 1 || s.k < 1 || s.k > s.n)
    throw std::invalid_argument("--shard " + text + ": expected K/N with 1 <= K <= N <= 999999 (e.g. 2/8)");
  return s;
}

int shardOfClip(const std::string& key, int n) {
  const std::string h = formats::sha256Hex(key);
  const uint64_t x = std::stoull(h.substr(0, 16), nullptr, 16);
  return static_cast<int>(x % static_cast<uint64_t>(n)) + 1;
}

std::string shardSummaryName(const Shard& s) {
  return "summary.shard-" + std::to_string(s.k) + "-of-" + std::to_string(s.n) + ".json";
}

}  // namespace mrac::tool
