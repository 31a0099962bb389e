// Where mrac's own files are at run time: the bundled robots (models/) and the demo clip (data/).
// Found relative to the executable, so that an installed mrac (bin/mrac beside share/mrac/) moved to
// any prefix, and one run from its build tree, both find them; nothing else names these folders.
#pragma once

#include <string>

namespace mrac::formats {

/// The folder holding mrac's models/ and data/, the first of:
/// 1. $MRAC_SHARE_DIR, when set and not empty (taken as given: a wrong one is reported where it is used);
/// 2. <executable dir>/../share/mrac (the installed layout; the executable from /proc/self/exe), when it
///    holds models/;
/// 3. the source tree mrac was built from (a build tree's executables: tests, tools), when it holds models/;
/// 4. the configured install location (CMAKE_INSTALL_PREFIX/share/mrac: programs of other projects
///    linking the installed libraries), when it holds models/.
/// Otherwise the candidate of 2 (or of 3 without /proc), so that messages name where it was looked for.
std::string shareDir();

/// shareDir()/models: the bundled robots (robots by name after $MRAC_MODELS_PATH, the default robot).
std::string bundledModelsDir();

/// The robot used when none is given: the bundled ASIMO-class model's folder (bundledModelsDir()/asimo).
std::string defaultRobot();

}  // namespace mrac::formats
