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

/// Loads a robot from a config file, or from a directory holding `<dirname>.json` (e.g. models/asimo).
/// `urdf_override`, when not empty, replaces the config's URDF path. Throws ModelError / ConfigError.
Robot loadRobot(const std::string& config_or_dir, const std::string& urdf_override = "");

/// The config file a robot argument refers to (a .json file, or <dir>/<dirname>.json).
std::string robotConfigPath(const std::string& config_or_dir);

}  // namespace mrac::formats
