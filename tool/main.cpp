// mrac: human motion capture → balanced humanoid motion. main only wires the subcommands.
#include <iostream>

#include "commands.hpp"
#include "mrac/formats/nearest_name.hpp"
#include "mrac/optimise/foot_zmp_solver.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
  // The program's choice, made once before any thread starts: Ipopt (the general force distribution)
  // factors its KKT systems with the dense MA27 of mrac::optimise instead of MUMPS, ~4x faster on
  // this 4-variable problem (docs/performance.md). The libraries never make it themselves.
  mrac::optimise::registerDenseMa27();
  CLI::App app{"mrac " MRAC_VERSION ": retarget mocap to a humanoid and filter it into balanced motion"};
  app.require_subcommand(1);
  app.set_version_flag("--version", mrac::tool::versionText());
  int exit_code = mrac::tool::kOk;
  mrac::tool::setup_run(app, exit_code);
  mrac::tool::setup_batch(app, exit_code);
  mrac::tool::setup_report(app, exit_code);
  mrac::tool::setup_verify(app, exit_code);
  mrac::tool::setup_inspect(app, exit_code);
  mrac::tool::setup_robots(app, exit_code);
  mrac::tool::setup_formats(app, exit_code);
  mrac::tool::setup_merge(app, exit_code);
  mrac::tool::setup_export(app, exit_code);
  // A first word that is no subcommand: say so (CLI11 alone says "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
      names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      const std::string near = mrac::formats::nearestName(argv[1], names);
      std::cerr << "mrac: unknown command '" << argv[1] << "'"
                << (near.empty() ? "" : " (did you mean '" + near + "'?)") << "; the commands are " << list
                << " (mrac --help)\n";
      return mrac::tool::kUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : mrac::tool::kUsage;
  }
  return exit_code;
}
