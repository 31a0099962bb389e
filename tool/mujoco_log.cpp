#include "mujoco_log.hpp"

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <mutex>

#include "mrac/formats/atomic_file.hpp"

#ifdef MRAC_HAVE_VERIFY
#include <mujoco/mujoco.h>
#endif

namespace mrac::tool {

namespace {

std::mutex g_mutex;
std::string g_path;

[[maybe_unused]] void logLine(const char* kind, const char* msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "MuJoCo %s: %s\n", kind, msg);
  if (g_path.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(g_path).parent_path(), ec);
  if (std::FILE* f = std::fopen(g_path.c_str(), "a")) {
    const std::time_t t = std::time(nullptr);
    char when[64] = "";
    std::tm tm{};
    if (::localtime_r(&t, &tm)) std::strftime(when, sizeof when, "%a %b %d %H:%M:%S %Y", &tm);
    std::fprintf(f, "%s\n%s: %s\n\n", when, kind, msg);
    std::fclose(f);
  }
}

#ifdef MRAC_HAVE_VERIFY
extern "C" void onMujocoWarning(const char* msg) { logLine("WARNING", msg); }
extern "C" void onMujocoError(const char* msg) {
  logLine("ERROR", msg);
  formats::removeTemporariesNow();
  std::exit(1);
}
#endif

}  // namespace

void keepMujocoLogIn(const std::string& dir) {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_path = (std::filesystem::path(dir.empty() ? "." : dir) / "MUJOCO_LOG.TXT").string();
  }
#ifdef MRAC_HAVE_VERIFY
  mju_user_warning = onMujocoWarning;
  mju_user_error = onMujocoError;
#endif
}

std::string mujocoLogPath() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_path;
}

}  // namespace mrac::tool
