// mrac merge: the shards' summaries of a batch (`mrac batch --shard K/N`, docs/cluster.md) into the
// summary.csv, summary.json and index.html a one-machine batch of the same clips writes (one writer:
// batch_summary.hpp); the shards missing, stopped or inconsistent are named and the merge refused.
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "batch_summary.hpp"
#include "commands.hpp"
#include "folder_lock.hpp"
#include "mrac/formats/regular_file.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

struct MergeOptions {
  std::string out;
  int shards = 0;  // 0: from the summaries found
};

struct ShardSummary {
  SummaryHead head;
  std::vector<ClipRecord> records;
  std::vector<size_t> positions;
  size_t library_clips = 0;
  std::string out;  // the batch's --out, as given (the index page's title)
};

ShardSummary readShard(const std::string& path, const Shard& s) {
  constexpr size_t kMaxSummary = 1u << 30;
  std::string text, error;
  if (!formats::readRegularFile(path, kMaxSummary, text, error))
    throw std::runtime_error(path + ": cannot read: " + error);
  ordered_json j;
  try {
    j = ordered_json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": malformed JSON (written by mrac batch --shard?): " + e.what());
  }
  ShardSummary r;
  r.head = summaryHeadFromJson(j, path);
  r.records = recordsFromJson(j.value("clips", ordered_json()), path);
  const auto sh = j.find("shard");
  if (sh == j.end() || !sh->is_object() || !sh->value("k", ordered_json()).is_number_integer() ||
      !sh->value("n", ordered_json()).is_number_integer() || !sh->value("positions", ordered_json()).is_array() ||
      !sh->value("library_clips", ordered_json()).is_number_unsigned() || !sh->value("out", ordered_json()).is_string())
    throw std::runtime_error(path + ": expected the object 'shard' {k, n, out, library_clips, positions}");
  if ((*sh)["k"].get<int>() != s.k || (*sh)["n"].get<int>() != s.n)
    throw std::runtime_error(path + ": says shard " + std::to_string((*sh)["k"].get<int>()) + "/" +
                             std::to_string((*sh)["n"].get<int>()) + ", its name " + std::to_string(s.k) + "/" +
                             std::to_string(s.n));
  r.library_clips = (*sh)["library_clips"].get<size_t>();
  r.out = (*sh)["out"].get<std::string>();
  for (const auto& p : (*sh)["positions"]) {
    if (!p.is_number_unsigned() || p.get<size_t>() >= r.library_clips)
      throw std::runtime_error(path + ": expected positions below library_clips in 'shard'");
    r.positions.push_back(p.get<size_t>());
  }
  if (r.positions.size() != r.records.size())
    throw std::runtime_error(path + ": " + std::to_string(r.records.size()) + " clips but " +
                             std::to_string(r.positions.size()) + " positions");
  return r;
}

int run_merge(const MergeOptions& o) {
  const std::string& out = o.out;
  // The shard summaries in the folder, by their count of shards.
  std::map<int, std::set<int>> found;
  const std::regex name(R"(summary\.shard-([0-9]{1,6})-of-([0-9]{1,6})\.json)");
  std::error_code ec;
  if (!fs::is_directory(out, ec)) {
    std::cerr << "mrac merge: " << out << ": expected the output folder of a sharded batch (not a folder)\n";
    return kBadInput;
  }
  for (fs::directory_iterator it(out, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    std::smatch m;
    const std::string f = it->path().filename().string();
    if (std::regex_match(f, m, name)) found[std::stoi(m[2])].insert(std::stoi(m[1]));
  }
  int n = o.shards;
  if (n == 0) {
    if (found.empty()) {
      std::cerr << "mrac merge: " << out
                << ": no shard summaries (summary.shard-K-of-N.json): run mrac batch --shard K/N (or --slurm) first\n";
      return kShardsMissing;
    }
    if (found.size() > 1) {
      std::string counts;
      for (const auto& [k, v] : found) counts += (counts.empty() ? "" : ", ") + std::to_string(k);
      std::cerr << "mrac merge: " << out << ": summaries of batches cut into different numbers of shards (" << counts
                << "): give --shards N, or remove the stale summary.shard-*-of-*.json\n";
      return kShardsMissing;
    }
    n = found.begin()->first;
  }
  if (const std::string busy = lockOutputFolder(out, FolderLock::Shared); !busy.empty()) {  // not beside a whole batch
    std::cerr << "mrac merge: " << busy << "\n";
    return kOutput;
  }
  std::vector<ShardSummary> shards;
  std::vector<std::string> problems;  // one line per shard missing, stopped or inconsistent
  std::vector<int> to_rerun;
  for (int k = 1; k <= n; ++k) {
    const Shard s{k, n};
    const std::string path = (fs::path(out) / shardSummaryName(s)).string();
    const std::string label = "shard " + std::to_string(k) + "/" + std::to_string(n);
    if (!fs::exists(path, ec)) {
      problems.push_back(label + ": missing (no " + path + "): not run, still running, or killed");
      to_rerun.push_back(k);
      continue;
    }
    try {
      ShardSummary sh = readShard(path, s);
      const size_t before = problems.size();
      const SummaryCounts c = countRecords(sh.records);
      if (c.not_started > 0)
        problems.push_back(label + ": stopped on an output error, " + std::to_string(c.not_started) +
                           " clips not started (" + path + ")");
      if (!shards.empty()) {
        const ShardSummary& first = shards.front();
        if (sh.head.params_sha256 != first.head.params_sha256 || sh.head.robot != first.head.robot)
          problems.push_back(label + ": other parameters or robot than the first shard's (parameters_sha256 " +
                             sh.head.params_sha256.substr(0, 12) + " vs " + first.head.params_sha256.substr(0, 12) +
                             "): " + path);
        if (sh.library_clips != first.library_clips || sh.head.inputs != first.head.inputs)
          problems.push_back(label + ": saw another library (" + std::to_string(sh.library_clips) + " clips vs " +
                             std::to_string(first.library_clips) + ", or other inputs): " + path);
      }
      if (problems.size() > before) to_rerun.push_back(k);
      shards.push_back(std::move(sh));
    } catch (const std::exception& e) {
      problems.push_back(label + ": " + e.what());
      to_rerun.push_back(k);
    }
  }
  // Every clip of the library in exactly one shard.
  std::vector<const ClipRecord*> rows;
  if (problems.empty()) {
    rows.assign(shards.front().library_clips, nullptr);
    for (const ShardSummary& sh : shards)
      for (size_t i = 0; i < sh.positions.size(); ++i) {
        const ClipRecord*& slot = rows[sh.positions[i]];
        if (slot)
          problems.push_back("clip " + sh.records[i].path + " is in two shards: were they cut from the same library?");
        slot = &sh.records[i];
      }
    size_t lost = 0;
    for (const ClipRecord* r : rows) lost += r == nullptr;
    if (lost > 0)
      problems.push_back(std::to_string(lost) + " clips of the library are in no shard summary: were the shards cut " +
                         "from the same library?");
  }
  if (!problems.empty()) {
    for (const auto& p : problems) std::cerr << "  " << p << "\n";
    std::string list;
    for (int k : to_rerun) list += (list.empty() ? "" : ",") + std::to_string(k);
    std::cerr << "mrac merge: " << out << ": " << problems.size() << " problem" << (problems.size() > 1 ? "s" : "")
              << " in " << n << " shards; nothing merged"
              << (list.empty()
                      ? std::string()
                      : "; rerun shards " + list + " (mrac batch ... --shard K/" + std::to_string(n) +
                            ", or sbatch --array=" + list + " " +
                            (fs::path(out) / "slurm" / "mrac-batch.sbatch").string() + "), then mrac merge again")
              << "\n";
    return kShardsMissing;
  }
  std::vector<ClipRecord> records;
  for (const ClipRecord* r : rows) records.push_back(*r);
  const ShardSummary& first = shards.front();
  try {
    writeSummaryFiles(out, first.out, first.head, records);
  } catch (const std::exception& e) {
    std::cerr << "mrac merge: " << e.what() << "\n";
    return kOutput;
  }
  SummaryCounts c = countRecords(records);
  for (const auto& r : records)
    if (r.status == "failed") std::cerr << "  failed: " << r.path << ": " << r.summary << "\n";
  std::cerr << "mrac merge: " << n << " shards, " << c.clips << " clips (" << c.up_to_date << " up to date, "
            << c.failed << " failed); " << c.verdicts["feasible_as_is"] << " feasible as is, "
            << c.verdicts["feasible_after_filtering"] << " feasible after filtering, " << c.verdicts["infeasible"]
            << " infeasible, " << c.verdicts["failed"] << " failed; summary in "
            << (fs::path(out) / "summary.csv").string() << "\n";
  return c.failed > 0 ? kClipsFailed : kOk;
}

}  // namespace

void setup_merge(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<MergeOptions>();
  CLI::App* sub = app.add_subcommand("merge", "The shards' summaries of a batch (--shard, --slurm) into one summary");
  sub->add_option("out", opt->out, "The output folder the shards wrote into")->required();
  sub->add_option("--shards", opt->shards, "The number of shards (default: from the summaries found)")
      ->check(CLI::Range(1, 999999));
  sub->footer(
      "Writes <out>/summary.csv, summary.json and index.html from <out>/summary.shard-K-of-N.json, as a one-machine\n"
      "batch of the same clips would (timings aside). A shard missing (not run, killed), stopped or of other\n"
      "parameters is named and nothing is merged (exit 8): rerun it, then merge again. Exit 7 when clips failed.\n\n"
      "Example:\n"
      "  mrac merge out/");
  sub->callback([opt, &exit_code]() { exit_code = run_merge(*opt); });
}

}  // namespace mrac::tool
