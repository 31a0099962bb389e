// NumPy .npz archives read (docs/formats.md): the zip container (stored and deflated members, as
// np.savez and np.savez_compressed write them; ZIP64 sizes and offsets in the central directory
// honoured) and the .npy arrays in it (format 1.0, 2.0, 3.0; numeric dtypes bool, int8..int64,
// uint8..uint64, float32, float64, either byte order; fixed-width strings 'U' and 'S'; C or Fortran
// order, returned in C order). Object arrays (pickles) are refused, never unpickled.
//
// The archive is read whole (a regular file of at most `max_file_bytes`); the central directory is
// read at open, a member is located, inflated, CRC-checked and decoded only when asked for (a body
// model's vertex arrays need not be decoded when only a few are used). Every offset and size is
// checked against the file before use, a member's inflated size against `max_member_bytes` and
// against deflate's largest ratio (1032:1), so a hostile file gives a MocapError "file: what"
// (naming the member and the byte), never a read past the end or a huge allocation.
// Shared container facts with the writer: npz_format.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"  // MocapError

namespace mrac::formats {

/// One decoded .npy array.
struct NpyArray {
  std::string name;  // the member without ".npy"
  std::string descr;  // as written: "<f8", "<i8", "|b1", "<U6", ...
  char kind = 'f';  // 'f' float, 'i' signed, 'u' unsigned, 'b' bool, 'U' unicode, 'S' bytes
  std::vector<size_t> shape;  // {} for a scalar
  std::vector<double> numbers;  // numeric kinds: the elements in C order, converted to double
  std::vector<std::string> strings;  // 'U' (as UTF-8) and 'S': the elements, trailing NULs removed

  size_t size() const;  // the element count (1 for a scalar)
  bool numeric() const { return kind != 'U' && kind != 'S'; }
  std::string shapeText() const;  // "(3, 4)", "(5,)", "()"
};

struct NpzReadOptions {
  std::size_t max_file_bytes = std::size_t{2} << 30;  // 2 GiB: a larger file is refused before reading
  std::size_t max_member_bytes = std::size_t{2} << 30;  // an array's .npy bytes, inflated
};

/// Decodes the bytes of one .npy file; `where` names it in messages ("file: member x.npy").
NpyArray parseNpy(const std::string& bytes, const std::string& where);

class NpzArchive {
 public:
  /// Reads the central directory of .npz bytes held in memory; `source` names them in messages.
  static NpzArchive fromBytes(std::string bytes, const std::string& source, const NpzReadOptions& options = {});
  /// Reads a regular file of at most options.max_file_bytes. Throws MocapError.
  static NpzArchive fromFile(const std::string& path, const NpzReadOptions& options = {});

  const std::string& source() const { return source_; }
  /// The array names (members "NAME.npy" without the extension), in file order.
  std::vector<std::string> names() const;
  bool has(const std::string& name) const { return find(name) != nullptr; }
  /// Inflates (when deflated), checks the CRC-32 and decodes the array `name`. Throws MocapError
  /// naming the file and the member (an absent name included).
  NpyArray array(const std::string& name) const;

 private:
  struct Member {
    std::string name;  // as in the archive ("poses.npy")
    uint16_t method = 0;
    uint32_t crc = 0;
    uint64_t compressed = 0, uncompressed = 0, header_offset = 0;
  };
  const Member* find(const std::string& name) const;
  std::string source_;
  std::string bytes_;
  std::vector<Member> members_;
  NpzReadOptions options_;
};

}  // namespace mrac::formats
