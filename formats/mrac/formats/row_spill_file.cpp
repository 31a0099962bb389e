#include "mrac/formats/row_spill_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::formats {

namespace {
class FileRowSpill : public RowSpill {
 public:
  explicit FileRowSpill(const std::string& folder) : folder_(folder.empty() ? "." : folder) {
#ifdef O_TMPFILE
    fd_ = ::open(folder_.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
    if (fd_ < 0) {  // no O_TMPFILE here (or on this file system): a named file, unlinked at once
      std::string name = folder_ + "/.mrac-spill-XXXXXX";
      std::vector<char> buf(name.begin(), name.end());
      buf.push_back('\0');
      fd_ = ::mkostemp(buf.data(), O_CLOEXEC);
      if (fd_ < 0) fail("cannot make a temporary file for the IK's trajectory");
      ::unlink(buf.data());
    }
  }
  ~FileRowSpill() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FileRowSpill(const FileRowSpill&) = delete;
  FileRowSpill& operator=(const FileRowSpill&) = delete;

  void append(const double* x, size_t n) override {
    const char* p = reinterpret_cast<const char*>(x);
    size_t left = n * sizeof(double);
    off_t at = static_cast<off_t>(size_ * sizeof(double));
    while (left > 0) {
      const ssize_t w = ::pwrite(fd_, p, left, at);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) fail("cannot write the IK's trajectory to its temporary file");
      p += w;
      at += w;
      left -= static_cast<size_t>(w);
    }
    size_ += n;
  }

  void read(size_t offset, double* x, size_t n) const override {
    if (offset + n > size_) throw std::logic_error("RowSpill::read past what was appended");
    char* p = reinterpret_cast<char*>(x);
    size_t left = n * sizeof(double);
    off_t at = static_cast<off_t>(offset * sizeof(double));
    while (left > 0) {
      const ssize_t r = ::pread(fd_, p, left, at);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) fail("cannot read the IK's trajectory back from its temporary file");
      p += r;
      at += r;
      left -= static_cast<size_t>(r);
    }
  }

 private:
  [[noreturn]] void fail(const char* what) const {
    const int e = errno;
    throw OutputError(folder_ + ": " + what + ": " + (e ? std::strerror(e) : "end of file"));
  }
  std::string folder_;
  int fd_ = -1;
  size_t size_ = 0;  // doubles appended
};
}  // namespace

std::function<std::shared_ptr<RowSpill>()> fileRowSpills(const std::string& folder) {
  return [folder]() -> std::shared_ptr<RowSpill> { return std::make_shared<FileRowSpill>(folder); };
}

}  // namespace mrac::formats
