// NumPy .npz files written by hand (docs/formats.md "Exports"): a zip archive of stored (uncompressed)
// entries, one `.npy` file (format version 1.0) per array, as `numpy.savez` writes them and
// `numpy.load` reads them. Arrays are little-endian float64 ('<f8'), C order; strings are fixed-width
// unicode arrays ('<U<n>', UTF-32LE, n the longest string's code points). Zip entries carry their
// CRC-32 (zlib's crc32). No ZIP64: an archive or an entry of 4 GiB or more is refused (OutputError).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mrac::formats {

/// The bytes of one .npy file (v1.0): magic, header dict {'descr', 'fortran_order': False, 'shape'}
/// padded with spaces to a multiple of 64 bytes and ended by '\n', then the data.
std::string npyDoubles(const std::vector<size_t>& shape, const double* data);
std::string npyStrings(const std::vector<std::string>& strings);  // UTF-8 in, '<U<n>' of shape (count,)

/// An .npz whose entries are built in memory one by one, then written atomically (temporary, then rename).
class NpzWriter {
 public:
  /// `data` holds the product of `shape` doubles, row-major; shape {} is a scalar.
  void add(const std::string& name, const std::vector<size_t>& shape, const double* data);
  void addScalar(const std::string& name, double x) { add(name, {}, &x); }
  void addStrings(const std::string& name, const std::vector<std::string>& strings);
  /// Streams the archive (local headers and entries, central directory, end record) to a temporary
  /// renamed to `path` when complete. Throws OutputError naming `path`.
  void write(const std::string& path) const;

 private:
  struct Entry {
    std::string name;  // "NAME.npy"
    std::string bytes;
  };
  std::vector<Entry> entries_;
};

}  // namespace mrac::formats
