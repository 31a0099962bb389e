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
  FileRowSpill(const std::string& folder, const std::string& what)
      : folder_(folder.empty() ? "." : folder), what_(what) {
#ifdef O_TMPFILE
    fd_ = ::open(folder_.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
    if (fd_ < 0) {  // no O_TMPFILE here (or on this file system): a named file, unlinked at once
      std::string name = folder_ + "/.mrac-spill-XXXXXX";
      std::vector<char> buf(name.begin(), name.end());
      buf.push_back('\0');
      fd_ = ::mkostemp(buf.data(), O_CLOEXEC);
      if (fd_ < 0) fail("cannot make a temporary file for " + what_);
      ::unlink(buf.data());
    }
  }
  ~FileRowSpill() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FileRowSpill(const FileRowSpill&) = delete;
  FileRowSpill& operator=(const FileRowSpill&) = delete;

  void append(const double* x, size_t n) override {
    transfer(const_cast<double*>(x), n, size_, true);
    size_ += n;
  }
  void read(size_t offset, double* x, size_t n) const override {
    if (offset + n > size_) throw std::logic_error("RowSpill::read past what was appended");
    transfer(x, n, offset, false);
  }

 private:
  // n doubles at `offset` (in doubles) of the file written from x, or read into it.
  void transfer(double* x, size_t n, size_t offset, bool write) const {
    char* p = reinterpret_cast<char*>(x);
    size_t left = n * sizeof(double);
    off_t at = static_cast<off_t>(offset * sizeof(double));
    while (left > 0) {
      const ssize_t k = write ? ::pwrite(fd_, p, left, at) : ::pread(fd_, p, left, at);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0)
        fail(write ? "cannot write " + what_ + " to its temporary file"
                   : "cannot read " + what_ + " back from its temporary file");
      p += k;
      at += k;
      left -= static_cast<size_t>(k);
    }
  }
  [[noreturn]] void fail(const std::string& what) const {
    const int e = errno;
    throw OutputError(folder_ + ": " + what + ": " + (e ? std::strerror(e) : "end of file"));
  }
  std::string folder_, what_;
  int fd_ = -1;
  size_t size_ = 0;  // doubles appended
};
}  // namespace

std::function<std::shared_ptr<RowSpill>()> fileRowSpills(const std::string& folder, const std::string& what) {
  return [folder, what]() -> std::shared_ptr<RowSpill> { return std::make_shared<FileRowSpill>(folder, what); };
}

}  // namespace mrac::formats
