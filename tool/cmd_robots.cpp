// mrac robots: the robots `--robot NAME` takes (formats::namedRobots), each loaded: mass, DoF and where
// its URDF comes from, or why it cannot be loaded here (a package:// URDF missing, with where to get it).
#include <cstdio>
#include <exception>
#include <string>

#include "commands.hpp"
#include "mrac/formats/robot_loader.hpp"

namespace mrac::tool {

namespace {
int run_robots() {
  const std::vector<formats::NamedRobot> robots = formats::namedRobots();
  std::string dirs;
  for (const std::string& d : formats::robotModelDirs()) dirs += (dirs.empty() ? "" : ":") + d;
  std::printf("robots by name (--robot NAME), from %s:\n", dirs.c_str());
  if (robots.empty()) std::printf("  none\n");
  int unavailable = 0;
  for (const formats::NamedRobot& r : robots) {
    try {
      const Robot robot = formats::loadRobot(r.config);  // model.source: the URDF it resolved to
      std::printf("  %-10s %7.2f kg %3d DoF  urdf %s\n", r.name.c_str(), robot.model.total_mass, robot.model.nj,
                  robot.model.source.c_str());
    } catch (const std::exception& e) {
      ++unavailable;
      std::printf("  %-10s unavailable: %s\n", r.name.c_str(), e.what());
    }
  }
  std::string path;
  for (const std::string& d : formats::robotDescriptionPath()) path += (path.empty() ? "" : ":") + d;
  std::printf("package:// URDFs are searched in %s (MRAC_ROBOT_PATH first)\n",
              path.empty() ? "(nothing)" : path.c_str());
  return unavailable ? kBadInput : kOk;
}
}  // namespace

void setup_robots(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("robots", "List the robots --robot takes by name, with their mass, DoF and URDF");
  sub->footer(
      "Robots by name are the folders <name>/<name>.json of $MRAC_MODELS_PATH (colon-separated) and the bundled\n"
      "models/ (in share/mrac/ beside an installed mrac, the source tree from a build tree; $MRAC_SHARE_DIR\n"
      "overrides: mrac --version names it). A config's package://PACKAGE/PATH URDF is found in $MRAC_ROBOT_PATH,\n"
      "then the compiled-in default.\n"
      "Exit status 3 when a robot cannot be loaded (the line says why and where to get its URDF).");
  sub->callback([&exit_code]() { exit_code = run_robots(); });
}

}  // namespace mrac::tool
