#include "slurm_jobs.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "flag_bounds.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;

namespace {

const char* const kSlurmFlags[] = {"slurm", "submit", "array-size", "sbatch-option"};

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The running executable, for the jobs (on a cluster, a path every node sees).
std::string selfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("mrac") : p.string();
}

}  // namespace

void addSlurmFlags(CLI::App* sub, SlurmOptions& o) {
  sub->add_flag("--slurm", o.enabled,
                "Write the Slurm jobs of this batch (an array of --shard K/N tasks, then mrac merge) into OUT/slurm/ "
                "instead of processing the clips (docs/cluster.md)");
  sub->add_option("--array-size", o.array_size,
                  "--slurm: the shards, one array task each (default: one per clip, at most " +
                      std::to_string(kDefaultArraySize) + ")")
      ->transform(bounded(1, 100000, "", "at least one shard", "more array tasks than a Slurm cluster takes", true));
  sub->add_option("--sbatch-option", o.sbatch_options,
                  "--slurm: an sbatch option for both jobs, e.g. --sbatch-option=--time=1:00:00 or "
                  "--sbatch-option partition=short (repeatable)");
  sub->add_flag("--submit", o.submit, "--slurm: also submit the jobs (sbatch)");
}

std::vector<std::string> batchArguments(const CLI::App* sub) {
  std::vector<std::string> args, inputs;
  for (const CLI::Option* opt : sub->get_options()) {
    if (opt->count() == 0) continue;
    if (opt->get_positional()) {
      for (const auto& r : opt->results()) inputs.push_back(r);
      continue;
    }
    if (opt->get_lnames().empty()) continue;  // --help has one; every option of batch too
    const std::string name = opt->get_lnames().front();
    if (std::find(std::begin(kSlurmFlags), std::end(kSlurmFlags), name) != std::end(kSlurmFlags)) continue;
    for (const auto& r : opt->results()) args.push_back("--" + name + "=" + r);
  }
  args.insert(args.end(), inputs.begin(), inputs.end());
  return args;
}

int writeSlurmJobs(const CLI::App* sub, const std::string& out, size_t clips, int jobs, const SlurmOptions& o) {
  const int n = o.array_size > 0 ? o.array_size : static_cast<int>(std::clamp<size_t>(clips, 1, kDefaultArraySize));
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  const fs::path dir = fs::absolute(fs::path(out) / "slurm", ec);
  std::vector<std::string> directives;
  for (std::string opt : o.sbatch_options) {
    if (opt.find_first_of("\r\n") != std::string::npos || opt.empty()) {
      std::cerr << "mrac batch: --sbatch-option '" << opt << "': expected one sbatch option on one line\n";
      return kUsage;
    }
    directives.push_back("#SBATCH " + (opt[0] == '-' ? opt : "--" + opt));
  }
  const bool cpus_given = std::any_of(o.sbatch_options.begin(), o.sbatch_options.end(), [](const std::string& opt) {
    return opt.find("cpus-per-task") != std::string::npos || opt.rfind("-c", 0) == 0;
  });
  if (jobs > 1 && !cpus_given) directives.insert(directives.begin(), "#SBATCH --cpus-per-task=" + std::to_string(jobs));
  if (dir.string().find_first_of(" \t%\"'\\") != std::string::npos) {
    std::cerr
        << "mrac batch: " << dir.string()
        << ": the jobs' log path goes on an #SBATCH line, which takes no spaces, quotes or '%': give another --out\n";
    return kUsage;
  }
  try {
    formats::checkWritableFolder(dir.string());
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kOutput;
  }
  std::string task = "exec " + shellQuote(selfPath()) + " batch";
  for (const std::string& a : batchArguments(sub)) task += " " + shellQuote(a);
  task += " --shard \"${SLURM_ARRAY_TASK_ID}/" + std::to_string(n) + "\"\n";
  std::string head = "#!/bin/bash\n";
  std::string extra;
  for (const auto& d : directives) extra += d + "\n";
  const std::string batch_script = (dir / "mrac-batch.sbatch").string(),
                    merge_script = (dir / "mrac-merge.sbatch").string(), submit_script = (dir / "submit.sh").string();
  const std::string batch =
      head + "# Written by `mrac batch --slurm` (docs/cluster.md): array task K runs shard K/" + std::to_string(n) +
      " of the batch into\n# " + out +
      ". A task killed, preempted or requeued resumes where it stopped (finished clips are skipped);\n"
      "# resubmit shard K alone with: sbatch --array=K " +
      batch_script + "\n#SBATCH --job-name=mrac-batch\n#SBATCH --array=1-" + std::to_string(n) +
      "\n#SBATCH --output=" + (dir / "batch-%A_%a.log").string() + "\n#SBATCH --open-mode=append\n#SBATCH --requeue\n" +
      extra + "cd " + shellQuote(cwd.string()) + " || exit 1\n" + task;
  const std::string merge =
      head +
      "# Written by `mrac batch --slurm`: after the array (afterany), merges the shards' "
      "summaries; names the shards missing (exit 8).\n#SBATCH --job-name=mrac-merge\n#SBATCH --output=" +
      (dir / "merge-%j.log").string() + "\n" + extra + "cd " + shellQuote(cwd.string()) + " || exit 1\nexec " +
      shellQuote(selfPath()) + " merge " + shellQuote(out) + "\n";
  const std::string submit =
      head +
      "# Written by `mrac batch --slurm`: submits the array of shards, then the merge after it (afterany:\n"
      "# it runs however the tasks end).\nset -euo pipefail\narray=$(sbatch --parsable " +
      shellQuote(batch_script) + ")\narray=${array%%;*}\nmerge=$(sbatch --parsable --dependency=afterany:\"$array\" " +
      shellQuote(merge_script) + ")\nmerge=${merge%%;*}\necho \"mrac: array job $array (shards 1-" + std::to_string(n) +
      "), merge job $merge\"\n";
  try {
    formats::writeFileAtomic(batch_script, batch);
    formats::writeFileAtomic(merge_script, merge);
    formats::writeFileAtomic(submit_script, submit);
    ::chmod(submit_script.c_str(), 0755);
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kOutput;
  }
  std::cerr << "mrac batch: " << clips << " clips in " << n << " shards: wrote " << batch_script << ", " << merge_script
            << " and " << submit_script << "\n";
  if (!o.submit) {
    std::cerr << "mrac batch: submit them with " << submit_script << " (or --submit)\n";
    return kOk;
  }
  std::fflush(stdout);
  const int rc = std::system(("bash " + shellQuote(submit_script)).c_str());
  if (rc != 0) {
    std::cerr << "mrac batch: " << submit_script << " failed (sbatch"
              << (WIFEXITED(rc) ? " exit " + std::to_string(WEXITSTATUS(rc)) : std::string(" killed"))
              << "): is Slurm's sbatch on the PATH and the cluster up? The scripts stay in " << dir.string() << "\n";
    return kFailure;
  }
  return kOk;
}

}  // namespace mrac::tool
