// mrac --version: the version, the commit it was built from, the compiler and build type, and the
// optional parts built in (Ipopt's linear solver, MuJoCo for verify), with their versions.
#pragma once

#include <string>

namespace mrac::tool {

std::string versionText();

}  // namespace mrac::tool
