#include "folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>

#include "mrac/formats/atomic_file.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;

std::string lockOutputFolder(const std::string& dir, FolderLock mode) {
  const std::string path = (fs::path(dir) / ".mrac-batch.lock").string();
  const bool exclusive = mode == FolderLock::Exclusive;
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 && errno == EACCES && !exclusive)
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);  // another user's: a shared lock reads
  if (fd < 0) return formats::withSystemReason(path + ": cannot create the lock file", errno);
  if (::flock(fd, (exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
    const int err = errno;
    if (err != EWOULDBLOCK) {
      ::close(fd);
      return formats::withSystemReason(path + ": cannot lock", err);
    }
    // Held shared (runs) or exclusively (a batch, whose PID is in the file): a shared lock tells them apart.
    const bool by_runs = exclusive && ::flock(fd, LOCK_SH | LOCK_NB) == 0;
    char buf[32] = {};
    const ssize_t n = by_runs ? 0 : ::pread(fd, buf, sizeof buf - 1, 0);
    ::close(fd);  // releases the probe's shared lock too
    if (by_runs)
      return dir + ": an mrac run is writing to this output folder: wait for it to end, or give another --out";
    std::string pid = n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    return dir + ": another mrac batch" + (pid.empty() ? std::string() : " (pid " + pid + ")") +
           " is writing to this output folder: wait for it to end, or give another --out";
  }
  if (exclusive) {
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) == 0) (void)!::pwrite(fd, pid.data(), pid.size(), 0);
  }
  return "";  // fd stays open: the lock lasts as long as the process
}

}  // namespace mrac::tool
