#include "mrac/formats/regular_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace mrac::formats {

namespace {

std::string systemReason(int err) { return std::error_code(err, std::generic_category()).message(); }

std::string kindReason(mode_t m) {
  if (S_ISREG(m)) return "";
  if (S_ISDIR(m)) return "a folder, not a file";
  if (S_ISFIFO(m)) return "a FIFO (named pipe), not a regular file";
  if (S_ISCHR(m) || S_ISBLK(m)) return "a device, not a regular file";
  if (S_ISSOCK(m)) return "a socket, not a regular file";
  return "not a regular file";
}

std::string statReason(int err) {
  if (err == ENOENT) return "no such file (or a broken symbolic link)";
  if (err == ELOOP) return "a symbolic link loop";
  return systemReason(err);
}

}  // namespace

std::string notRegularFileReason(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return statReason(errno);
  return kindReason(st.st_mode);
}

bool readRegularFile(const std::string& path, std::size_t limit, std::string& text, std::string& error) {
  text.clear();
  // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    error = "cannot open: " + statReason(err);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    error = kindReason(st.st_mode);
    if (error.empty()) error = "cannot read: " + systemReason(errno);
    ::close(fd);
    return false;
  }
  if (static_cast<unsigned long long>(st.st_size) > limit) {
    error = std::to_string(st.st_size) + " bytes, more than the " + std::to_string(limit) + " this file may hold";
    ::close(fd);
    return false;
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  text.resize(static_cast<std::size_t>(st.st_size) + 1);  // the claimed size, and one byte more to see a file that grew
  std::size_t have = 0;
  for (;;) {
    if (have == text.size()) {
      if (text.size() > limit) break;
      text.resize(std::min<std::size_t>(limit + 1, std::max<std::size_t>(4096, text.size() * 2)));
    }
    const ssize_t n = ::read(fd, &text[have], text.size() - have);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      error = "cannot read: " + systemReason(err);
      return false;
    }
    if (n == 0) break;
    have += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (have > limit) {
    error = "more than the " + std::to_string(limit) + " bytes this file may hold";
    text.clear();
    return false;
  }
  text.resize(have);
  return true;
}

}  // namespace mrac::formats
