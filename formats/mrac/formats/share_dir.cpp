#include "mrac/formats/share_dir.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace mrac::formats {

namespace fs = std::filesystem;

// MRAC_SHARE_FROM_BINDIR (the install layout: the share folder relative to the executable's folder),
// MRAC_SOURCE_SHARE_DIR and MRAC_INSTALL_SHARE_DIR: set for this file only by formats/CMakeLists.txt.
namespace {
bool holdsModels(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "models", ec);
}
}  // namespace

std::string shareDir() {
  if (const char* env = std::getenv("MRAC_SHARE_DIR"); env && *env) return fs::path(env).lexically_normal().string();
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);  // the file itself, whatever folder mrac runs in
  const fs::path installed = ec ? fs::path() : (exe.parent_path() / MRAC_SHARE_FROM_BINDIR).lexically_normal();
  if (!installed.empty() && holdsModels(installed)) return installed.string();
  for (const char* dir : {MRAC_SOURCE_SHARE_DIR, MRAC_INSTALL_SHARE_DIR})
    if (holdsModels(dir)) return fs::path(dir).lexically_normal().string();
  return installed.empty() ? fs::path(MRAC_SOURCE_SHARE_DIR).lexically_normal().string() : installed.string();
}

std::string bundledModelsDir() { return (fs::path(shareDir()) / "models").string(); }

std::string defaultRobot() { return (fs::path(bundledModelsDir()) / "asimo").string(); }

}  // namespace mrac::formats
