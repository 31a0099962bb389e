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
      return dir +
             ": an mrac run or a batch shard (--shard) is writing to this output folder: wait for it to end, "
             "or give another --out";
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

std::string lockShardOfFolder(const std::string& dir, int k, int n) {
  if (std::string busy = lockOutputFolder(dir, FolderLock::Shared); !busy.empty()) return busy;
  const std::string shard = std::to_string(k) + "/" + std::to_string(n);
  const std::string path =
      (fs::path(dir) / (".mrac-batch.shard-" + std::to_string(k) + "-of-" + std::to_string(n) + ".lock")).string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return formats::withSystemReason(path + ": cannot create the lock file of shard " + shard, errno);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[128] = {};
    const ssize_t got = err == EWOULDBLOCK ? ::pread(fd, buf, sizeof buf - 1, 0) : 0;
    ::close(fd);
    if (err != EWOULDBLOCK) return formats::withSystemReason(path + ": cannot lock", err);
    std::string who = got > 0 ? std::string(buf, static_cast<size_t>(got)) : std::string();
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    return dir + ": shard " + shard + " of this batch is already running" + (who.empty() ? "" : " (" + who + ")") +
           ": wait for it to end (or cancel it)";
  }
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const std::string who = "pid " + std::to_string(::getpid()) + " on " + host + "\n";
  if (::ftruncate(fd, 0) == 0) (void)!::pwrite(fd, who.data(), who.size(), 0);
  return "";  // fd stays open, as the folder's shared lock
}

}  // namespace mrac::tool
