// Subcommand wiring: each subcommand file has setup_<name>(CLI::App&) registering its options and
// its callback, which calls the library.
#pragma once

#include <CLI/CLI.hpp>

namespace mrac::tool {

/// Exit codes (docs/cli.md).
enum Exit {
  kOk = 0,
  kFailure = 1,
  kUsage = 2,
  kBadInput = 3,
  kOutput = 4,
  kInfeasible = 5,  // the clip cannot be balanced (run, report)
  kReplayFell = 6,  // feasible, but the MuJoCo replay (or closed loop) did not stand (run --verify, verify)
  kClipsFailed = 7,  // batch: at least one clip could not be read or processed (counts in the summary)
  kShardsMissing = 8,  // merge: shards missing, stopped or inconsistent (named), nothing merged
};

void setup_inspect(CLI::App& app, int& exit_code);
void setup_run(CLI::App& app, int& exit_code);
void setup_batch(CLI::App& app, int& exit_code);
void setup_merge(CLI::App& app, int& exit_code);
void setup_report(CLI::App& app, int& exit_code);
void setup_verify(CLI::App& app, int& exit_code);
void setup_robots(CLI::App& app, int& exit_code);
void setup_formats(CLI::App& app, int& exit_code);
void setup_export(CLI::App& app, int& exit_code);

}  // namespace mrac::tool
