// The IK bounds and task weights a robot config may set (config "ik", docs/robot-config.md): each a
// field of IkOptions by name, with the range a value must be in and why. What is not set keeps
// IkOptions' default, so a config without "ik" gives the IK of before (bit for bit).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrac/ik/cclik.hpp"

namespace mrac::ik {

struct IkSetting {
  const char* key;  // the config's key, e.g. "max_acceleration"
  const char* unit;  // "rad/s^2", "1/m^2", ...
  double lo, hi;  // the value must be in [lo, hi] (lo excluded when lo_open)
  bool lo_open;
  const char* meaning;  // what it sets (IkOptions' field, docs/ik.md)
  double& (*field)(IkOptions&);
};

/// Every setting, in the order docs/robot-config.md lists them.
const std::vector<IkSetting>& ikSettings();
/// The setting of `key`, or nullptr.
const IkSetting* findIkSetting(const std::string& key);
/// "expected a number in (0, 10000] rad/s^2" (what a message says of a value outside the range).
std::string ikSettingExpected(const IkSetting& s);
/// Sets each (key, value) on `o`. Throws std::invalid_argument naming the key for an unknown key or a
/// value outside its range (robot_loader checks them first, naming the file and the line).
void applyIkSettings(const std::vector<std::pair<std::string, double>>& settings, IkOptions& o);

}  // namespace mrac::ik
