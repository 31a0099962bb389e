// Robot config JSON (docs/robot-config.md) → RobotConfig, and config + URDF → Robot.
#pragma once

#include <string>
#include <vector>

#include "mrac/robot.hpp"

namespace mrac::formats {

/// Parses config JSON text; `source` names it in messages. Throws ConfigError (with line and column
/// for malformed JSON, the field for a wrong or missing value).
RobotConfig parseRobotConfig(const std::string& json_text, const std::string& source);

/// A robot's two input files, read and parsed: the URDF description as written and the config.
struct RobotFiles {
  ModelDescription urdf;
  RobotConfig config;
};
/// Reads the config (a .json file or a directory holding `<dirname>.json`) and the URDF it names
/// (or `urdf_override`). Throws ModelError / ConfigError.
RobotFiles readRobotFiles(const std::string& config_or_dir, const std::string& urdf_override = "");

/// The checks of a built robot's soles (ConfigError naming the config file and the field): each sole
/// polygon convex (turning counter-clockwise once around), each sole frame upright in the standing
/// posture (z up, tilted at most 0.2 rad), and the two at one height (within 5 mm).
void checkSoles(const Robot& robot);

/// Loads a robot from a config file, or from a directory holding `<dirname>.json` (e.g. models/asimo).
/// `urdf_override`, when not empty, replaces the config's URDF path. The soles are checked (checkSoles).
/// Throws ModelError / ConfigError.
Robot loadRobot(const std::string& config_or_dir, const std::string& urdf_override = "");

/// The config file a robot argument refers to: a .json file, <dir>/<dirname>.json, or for a bare name
/// that is no file or folder here (`h1`, `g1`), <models>/<name>/<name>.json from the first models folder
/// that has it (robotModelDirs). Throws ConfigError for an unknown name, listing the names there are.
std::string robotConfigPath(const std::string& config_or_dir);

/// Folders searched for robots by name: $MRAC_MODELS_PATH (colon-separated), then the bundled models/.
std::vector<std::string> robotModelDirs();
/// Folders searched for package://PACKAGE/PATH URDFs (PACKAGE a folder in one of them):
/// $MRAC_ROBOT_PATH (colon-separated, as ROS_PACKAGE_PATH), then the compiled-in default
/// (CMake MRAC_ROBOT_PATH_DEFAULT: ../shared/corpus/robots beside the source tree).
std::vector<std::string> robotDescriptionPath();

struct NamedRobot {
  std::string name;  // the folder name, as --robot takes it
  std::string config;  // its <name>.json
};
/// Every robot by name, the first models folder winning a name, sorted by name within a folder.
std::vector<NamedRobot> namedRobots();

/// The URDF file a config names: a path relative to the config file, or package://PACKAGE/PATH found
/// in robotDescriptionPath(). Throws ConfigError when a package URDF is in none of the folders (the
/// message names them, the config's urdf_source and MRAC_ROBOT_PATH).
std::string resolveUrdf(const RobotConfig& config);

}  // namespace mrac::formats
