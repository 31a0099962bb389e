// URDF → ModelDescription (SI units, plain data). Uses urdfdom; its diagnostics are captured and
// reported in the exception, with the file name.
#pragma once

#include <string>

#include "mrac/model.hpp"

namespace mrac::formats {

/// Parses URDF text. `source` names the text in messages. Throws ModelError.
ModelDescription parseUrdf(const std::string& xml, const std::string& source);
/// Reads and parses a URDF file. Throws ModelError (unreadable file, malformed URDF).
ModelDescription readUrdf(const std::string& path);

}  // namespace mrac::formats
