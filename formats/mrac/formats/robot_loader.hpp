// Robot config JSON (docs/robot-config.md) → RobotConfig, and config + URDF → Robot.
#pragma once

#include <string>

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

/// The config file a robot argument refers to (a .json file, or <dir>/<dirname>.json).
std::string robotConfigPath(const std::string& config_or_dir);

}  // namespace mrac::formats
