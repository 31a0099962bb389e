// mrac: human motion capture → balanced humanoid motion. main only wires the subcommands.
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mrac " MRAC_VERSION ": retarget mocap to a humanoid and filter it into balanced motion"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("mrac ") + MRAC_VERSION);
  int exit_code = mrac::tool::kOk;
  mrac::tool::setup_run(app, exit_code);
  mrac::tool::setup_batch(app, exit_code);
  mrac::tool::setup_report(app, exit_code);
  mrac::tool::setup_verify(app, exit_code);
  mrac::tool::setup_inspect(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : mrac::tool::kUsage;
  }
  return exit_code;
}
