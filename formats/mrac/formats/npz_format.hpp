// The NumPy .npy / .npz container facts shared by the writer (npz_writer.cpp) and the reader
// (npz_reader.cpp): the .npy magic, the zip record signatures, little-endian words and the zip CRC-32.
//
// .npy (numpy/lib/format.py): "\x93NUMPY", major and minor version (1.0: a 16-bit header length;
// 2.0 and 3.0: 32-bit), the header: a Python dict literal {'descr': ..., 'fortran_order': ...,
// 'shape': (...), } padded with spaces and ended by '\n', then the data.
// .npz: a zip archive (APPNOTE 6.3) with one NAME.npy entry per array, stored or deflated
// (np.savez / np.savez_compressed).
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>

namespace mrac::formats::npz {

inline const std::string& npyMagic() {
  static const std::string m("\x93NUMPY", 6);
  return m;
}

constexpr uint32_t kLocalHeader = 0x04034b50;  // "PK\3\4"
constexpr uint32_t kCentralHeader = 0x02014b50;  // "PK\1\2"
constexpr uint32_t kEndOfCentral = 0x06054b50;  // "PK\5\6"
constexpr uint16_t kStored = 0, kDeflated = 8;  // compression methods
constexpr size_t kLocalHeaderBytes = 30, kCentralHeaderBytes = 46, kEndOfCentralBytes = 22;

inline bool littleEndian() {
  const uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

inline void put16(std::string& s, uint32_t x) {
  s += static_cast<char>(x & 0xff);
  s += static_cast<char>((x >> 8) & 0xff);
}
inline void put32(std::string& s, uint32_t x) {
  put16(s, x & 0xffff);
  put16(s, x >> 16);
}
/// Little-endian words at `p` (the caller has checked that the bytes are there).
inline uint32_t get16(const char* p) {
  return static_cast<uint32_t>(static_cast<unsigned char>(p[0])) |
         (static_cast<uint32_t>(static_cast<unsigned char>(p[1])) << 8);
}
inline uint32_t get32(const char* p) { return get16(p) | (get16(p + 2) << 16); }
inline uint64_t get64(const char* p) { return get32(p) | (static_cast<uint64_t>(get32(p + 4)) << 32); }

/// The zip CRC-32 of `n` bytes (zlib's crc32 takes a uInt length: fed in pieces of 1 GiB).
inline uint32_t crc32Of(const char* data, size_t n) {
  uLong crc = crc32(0L, Z_NULL, 0);
  for (size_t at = 0; at < n;) {
    const size_t k = std::min<size_t>(n - at, size_t{1} << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(data + at), static_cast<uInt>(k));
    at += k;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace mrac::formats::npz
