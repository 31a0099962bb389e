// Temporary files of atomic writes (NAME.tmp-PID, renamed into place when complete), removed when
// the write fails and when the process is stopped by SIGINT, SIGTERM or SIGHUP; and the checks a
// writer makes before computing (docs/robustness.md "Crash-safe batches").
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace mrac::formats {

/// The temporary name of `path` for this process: `path + ".tmp-" + pid`.
std::string tempName(const std::string& path);

/// The PID in `filename` when it is the temporary of an atomic write of an mrac output
/// (`NAME.EXT.tmp-PID` or `NAME.EXT.tmp-PID.N`, EXT one of h5, json, html, csv and the exports' npz, yaml,
/// xml, PID and N all digits), else -1.
/// `take.tmp-1.bvh`, a clip, and `take.tmp-1.h5`, its output, are not temporaries.
long temporaryOwner(const std::string& filename);

/// True when no process has this PID (kill(pid, 0) fails with ESRCH).
bool processIsDead(long pid);

/// A temporary file being written, registered (a fixed table, async-signal-safe) so that SIGINT,
/// SIGTERM and SIGHUP remove it before the process ends by the signal (handlers are installed on the
/// first use, for the signals whose action is the default). Removed by the destructor unless committed.
class TempFile {
 public:
  explicit TempFile(const std::string& final_path);
  /// The same with the temporary `tempName(final_path) + "." + n` for n > 0 (n = 0: the usual name):
  /// several temporaries of one output alive at once (the filter runs of a streamed record).
  TempFile(const std::string& final_path, int n);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  const std::string& path() const { return tmp_; }
  /// Renames the temporary to the final path; throws OutputError with the system's reason.
  void commit();

 private:
  std::string final_, tmp_;
  int slot_ = -1;
  bool committed_ = false;
};

/// A text output written as it goes (nothing of the size of the clip held in memory): a std::ostream
/// onto the temporary of `path` (a TempFile: removed unless committed, and on SIGINT/SIGTERM/SIGHUP),
/// buffered in 64 KiB, renamed into place by commit(). A failed write (a full disk) stops the writing
/// and commit() throws OutputError with the system's reason, as writeFileAtomic does.
class AtomicTextFile {
 public:
  explicit AtomicTextFile(const std::string& path);  // throws OutputError when the temporary cannot be created
  ~AtomicTextFile();
  AtomicTextFile(const AtomicTextFile&) = delete;
  AtomicTextFile& operator=(const AtomicTextFile&) = delete;

  std::ostream& stream() { return os_; }
  void write(std::string_view text) { os_.write(text.data(), static_cast<std::streamsize>(text.size())); }
  /// Flushes, closes and renames into place; throws OutputError (the first write error, or the rename's).
  void commit();

 private:
  class Buffer;
  std::string path_;
  TempFile tmp_;
  std::unique_ptr<Buffer> buf_;
  std::ostream os_;
};

/// Removes every registered temporary now (before an exit that skips the destructors).
void removeTemporariesNow();

/// Throws OutputError ("DIR: cannot write here: <reason>") unless a file can be created in `dir`
/// (created first when missing): called before hours of computing.
void checkWritableFolder(const std::string& dir);

/// `what` + ": " + strerror(errno) (thread-safe).
std::string withSystemReason(const std::string& what, int err);

}  // namespace mrac::formats
