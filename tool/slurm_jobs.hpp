// `mrac batch --slurm` (docs/cluster.md): the sbatch scripts of a sharded batch, an array whose task K
// runs `mrac batch ... --shard K/N` into the output folder and a job, dependent on the array, that runs
// `mrac merge`; submitted with --submit.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mrac::tool {

struct SlurmOptions {
  bool enabled = false;  // --slurm
  bool submit = false;  // --submit: sbatch them
  int array_size = 0;  // --array-size: the shards (0: one per clip, at most kDefaultArraySize)
  std::vector<std::string> sbatch_options;  // --sbatch-option: #SBATCH lines of both jobs
};
constexpr int kDefaultArraySize = 100;

/// Registers --slurm, --array-size, --sbatch-option and --submit on `batch`.
void addSlurmFlags(CLI::App* sub, SlurmOptions& o);

/// The batch's command line as parsed (every option given, as --name=value, then the inputs), without
/// the --slurm flags: what each array task runs, with --shard K/N after it.
std::vector<std::string> batchArguments(const CLI::App* sub);

/// Writes OUT/slurm/mrac-batch.sbatch, mrac-merge.sbatch and submit.sh (the two sbatch calls), and
/// with --submit runs those calls; prints what to do next. `jobs` (the batch's --jobs) above 1 asks
/// each task for as many CPUs unless an --sbatch-option sets cpus-per-task. Returns the exit code.
int writeSlurmJobs(const CLI::App* sub, const std::string& out, size_t clips, int jobs, const SlurmOptions& o);

}  // namespace mrac::tool
