#include "mrac/formats/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <streambuf>
#include <system_error>

#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::formats {

namespace fs = std::filesystem;

namespace {

// The registry of live temporaries: fixed storage, lock-free slot states, so that a signal handler
// can read it. A slot is 0 free, 1 being filled, 2 holding a path.
constexpr int kSlots = 256;
constexpr size_t kPathMax = 4096;
struct Slot {
  std::atomic<int> state{0};
  char path[kPathMax];
};
Slot g_slots[kSlots];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads the slot states");

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

void unlinkRegistered() {  // async-signal-safe
  for (Slot& s : g_slots)
    if (s.state.load(std::memory_order_acquire) == 2) ::unlink(s.path);
}

std::atomic<bool> g_dying{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler sets it");

extern "C" void removeTemporariesAndDie(int sig) {
  const int saved = errno;
  // Other threads run on while this handler does: no new temporary from now on (registerTemporary
  // waits for the end), and a second pass after a pause removes one that a thread registered before
  // and created just after the first pass.
  g_dying.store(true, std::memory_order_seq_cst);
  unlinkRegistered();
  struct timespec pause {
    0, 50 * 1000 * 1000
  };
  ::nanosleep(&pause, nullptr);
  unlinkRegistered();
  errno = saved;
  // The default action (terminate) for the signal, raised again: it is blocked while the handler
  // runs, so the process ends when the handler returns, with the status the signal gives.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  ::sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  ::raise(sig);
}

void installHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : kSignals) {
      struct sigaction old {};
      if (::sigaction(sig, nullptr, &old) != 0) continue;
      // Keep an ignored signal ignored (nohup) and a handler someone else installed.
      if ((old.sa_flags & SA_SIGINFO) || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = removeTemporariesAndDie;
      ::sigemptyset(&sa.sa_mask);
      for (int other : kSignals) ::sigaddset(&sa.sa_mask, other);
      sa.sa_flags = SA_RESTART;
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

int registerTemporary(const std::string& path) {
  installHandlers();
  while (g_dying.load(std::memory_order_seq_cst)) ::pause();  // the process is ending: create nothing
  if (path.size() >= kPathMax) return -1;  // not registered: removed on errors, not on signals
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[i].state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(2, std::memory_order_release);
      return i;
    }
  }
  return -1;
}

void unregisterTemporary(int slot) {
  if (slot >= 0) g_slots[slot].state.store(0, std::memory_order_release);
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

std::string tempName(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

long temporaryOwner(const std::string& filename) {
  const size_t at = filename.rfind(".tmp-");
  if (at == std::string::npos) return -1;
  std::string pid = filename.substr(at + 5);
  const std::string base = filename.substr(0, at);
  const auto digits = [](const std::string& x) {
    return !x.empty() && x.size() <= 9 && x.find_first_not_of("0123456789") == std::string::npos;
  };
  if (const size_t dot = pid.find('.'); dot != std::string::npos) {  // PID.N: TempFile(path, n)
    if (!digits(pid.substr(dot + 1))) return -1;
    pid.resize(dot);
  }
  if (!digits(pid)) return -1;
  bool output = false;
  for (const char* ext : {".h5", ".json", ".html", ".csv", ".npz", ".yaml", ".xml"})  // outputs, exports (mrac export)
    output = output || (endsWith(base, ext) && base.size() > std::strlen(ext));
  return output ? std::stol(pid) : -1;
}

bool processIsDead(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

TempFile::TempFile(const std::string& final_path) : final_(final_path), tmp_(tempName(final_path)) {
  slot_ = registerTemporary(tmp_);
}

TempFile::TempFile(const std::string& final_path, int n)
    : final_(final_path), tmp_(tempName(final_path) + (n > 0 ? "." + std::to_string(n) : std::string())) {
  slot_ = registerTemporary(tmp_);
}

TempFile::~TempFile() {
  if (!committed_) ::unlink(tmp_.c_str());
  unregisterTemporary(slot_);
}

void TempFile::commit() {
  if (::rename(tmp_.c_str(), final_.c_str()) != 0) {
    const int err = errno;
    throw OutputError(withSystemReason(final_ + ": cannot rename the finished output into place", err));
  }
  committed_ = true;
  unregisterTemporary(slot_);
  slot_ = -1;
}

void removeTemporariesNow() { unlinkRegistered(); }

// The stream buffer of an AtomicTextFile: a fixed buffer written to the file descriptor when full.
// The first error is kept (and nothing more written); commit() reports it.
class AtomicTextFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd), buf_(new char[kSize]) { setp(buf_.get(), buf_.get() + kSize); }
  ~Buffer() override {
    if (fd_ >= 0) ::close(fd_);
  }
  int error() const { return err_; }
  // Writes what is buffered and closes the file: the first error (0 when none).
  int finish() {
    drain();
    if (fd_ >= 0 && ::close(fd_) != 0 && err_ == 0) err_ = errno;
    fd_ = -1;
    return err_;
  }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    std::streamsize done = 0;
    while (done < n) {
      if (pptr() == epptr() && !drain()) return done;
      const std::streamsize k = std::min<std::streamsize>(n - done, epptr() - pptr());
      std::memcpy(pptr(), s + done, static_cast<size_t>(k));
      pbump(static_cast<int>(k));
      done += k;
    }
    return done;
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  static constexpr size_t kSize = 64 * 1024;
  bool drain() {
    if (err_ != 0) return false;
    const char* p = pbase();
    size_t left = static_cast<size_t>(pptr() - pbase());
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        err_ = n < 0 ? errno : ENOSPC;
        return false;
      }
      p += n;
      left -= static_cast<size_t>(n);
    }
    setp(buf_.get(), buf_.get() + kSize);
    return true;
  }
  int fd_;
  int err_ = 0;
  std::unique_ptr<char[]> buf_;
};

namespace {
int createTemporary(const std::string& tmp, const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(withSystemReason(path + ": cannot create", errno));
  return fd;
}
}  // namespace

AtomicTextFile::AtomicTextFile(const std::string& path)
    : path_(path), tmp_(path), buf_(std::make_unique<Buffer>(createTemporary(tmp_.path(), path))), os_(buf_.get()) {}

AtomicTextFile::~AtomicTextFile() = default;

void AtomicTextFile::commit() {
  os_.flush();
  if (const int err = buf_->finish(); err != 0)
    throw OutputError(withSystemReason(path_ + ": write failed (disk full?)", err));
  tmp_.commit();
}

void checkWritableFolder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(dir + ": cannot create the output folder: " + ec.message());
  if (!fs::is_directory(dir, ec)) throw OutputError(dir + ": the output folder is not a folder");
  // A file the size of a block, written and removed: a read-only or full file system fails here.
  TempFile probe((fs::path(dir) / ".mrac-write-check.csv").string());
  const int fd = ::open(probe.path().c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    const int err = errno;
    throw OutputError(withSystemReason(dir + ": cannot write in the output folder", err));
  }
  static const char block[4096] = {};
  size_t done = 0;
  int err = 0;
  while (done < sizeof block && err == 0) {  // a short write, then the error of the next one
    const ssize_t n = ::write(fd, block + done, sizeof block - done);
    if (n > 0)
      done += static_cast<size_t>(n);
    else if (n == 0)
      err = ENOSPC;
    else if (errno != EINTR)
      err = errno;
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) throw OutputError(withSystemReason(dir + ": cannot write in the output folder", err));
}

std::string withSystemReason(const std::string& what, int err) {
  return what + ": " + std::error_code(err, std::generic_category()).message();
}

}  // namespace mrac::formats
