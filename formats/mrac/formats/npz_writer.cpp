#include "mrac/formats/npz_writer.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_writer.hpp"  // OutputError
#include "mrac/formats/npz_format.hpp"

namespace mrac::formats {

namespace {

static_assert(std::numeric_limits<double>::is_iec559, "npy '<f8' is IEEE 754 binary64");

using npz::littleEndian;
using npz::put16;
using npz::put32;

// A Python tuple: (), (3,), (3, 4).
std::string shapeText(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t k = 0; k < shape.size(); ++k) s += (k ? ", " : "") + std::to_string(shape[k]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

// Magic, version 1.0, header length, the header dict padded so that the data starts at a multiple of 64.
std::string npyHeader(const std::string& descr, const std::vector<size_t>& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shapeText(shape) + ", }";
  const size_t preamble = 10;  // magic (6), version (2), header length (2)
  size_t total = preamble + dict.size() + 1;  // + '\n'
  total = (total + 63) / 64 * 64;
  dict.append(total - preamble - dict.size() - 1, ' ');
  dict += '\n';
  if (dict.size() > 0xffff) throw OutputError("npy: header too long (" + std::to_string(dict.size()) + " bytes)");
  std::string h = npz::npyMagic() + std::string("\x01\x00", 2);
  put16(h, static_cast<uint32_t>(dict.size()));
  return h + dict;
}

// UTF-8 → code points (an invalid byte becomes U+FFFD).
std::u32string utf32(const std::string& s) {
  std::u32string out;
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    char32_t cp = n == 0 ? c : n == 1 ? (c & 0x1f) : n == 2 ? (c & 0x0f) : (c & 0x07);
    bool ok = n >= 0;
    for (int k = 1; ok && k <= n; ++k) {
      if (i + k >= s.size() || (static_cast<unsigned char>(s[i + k]) >> 6) != 2)
        ok = false;
      else
        cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3f);
    }
    if (!ok) {
      out += U'\uFFFD';
      ++i;
      continue;
    }
    out += cp;
    i += static_cast<size_t>(n) + 1;
  }
  return out;
}

}  // namespace

std::string npyDoubles(const std::vector<size_t>& shape, const double* data) {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  std::string s = npyHeader("<f8", shape);
  const size_t at = s.size();
  s.resize(at + 8 * n);
  if (n == 0) return s;
  if (littleEndian()) {
    std::memcpy(&s[at], data, 8 * n);
  } else {
    for (size_t k = 0; k < n; ++k) {
      unsigned char b[8];
      std::memcpy(b, data + k, 8);
      for (int i = 0; i < 8; ++i) s[at + 8 * k + i] = static_cast<char>(b[7 - i]);
    }
  }
  return s;
}

std::string npyStrings(const std::vector<std::string>& strings) {
  std::vector<std::u32string> u;
  size_t width = 1;  // numpy's '<U0' is legal but odd: at least one code point
  for (const auto& s : strings) {
    u.push_back(utf32(s));
    width = std::max(width, u.back().size());
  }
  std::string s = npyHeader("<U" + std::to_string(width), {strings.size()});
  for (const auto& w : u)
    for (size_t k = 0; k < width; ++k) put32(s, k < w.size() ? static_cast<uint32_t>(w[k]) : 0u);
  return s;
}

void NpzWriter::add(const std::string& name, const std::vector<size_t>& shape, const double* data) {
  entries_.push_back({name + ".npy", npyDoubles(shape, data)});
}

void NpzWriter::addStrings(const std::string& name, const std::vector<std::string>& strings) {
  entries_.push_back({name + ".npy", npyStrings(strings)});
}

// Zip (APPNOTE 6.3): per entry a local file header (method 0, stored) and the bytes; then the central
// directory and the end of central directory record. Time and date: 1980-01-01 00:00 (reproducible
// files). Streamed to the temporary file entry by entry (no second copy of the arrays).
void NpzWriter::write(const std::string& path) const {
  constexpr uint64_t kMax = 0xffffffffu;
  uint64_t total = 0;
  for (const Entry& e : entries_)
    total += npz::kLocalHeaderBytes + e.name.size() + e.bytes.size() + npz::kCentralHeaderBytes + e.name.size();
  if (entries_.size() > 0xffff || total + npz::kEndOfCentralBytes >= kMax)
    throw OutputError(path + ": the archive would be " + std::to_string(total) +
                      " bytes, 4 GiB or more (ZIP64 is not written): export fewer frames (--fps)");
  AtomicTextFile f(path);
  std::string central;
  uint32_t offset = 0;
  for (const Entry& e : entries_) {
    const uint32_t crc = npz::crc32Of(e.bytes.data(), e.bytes.size());
    const auto size = static_cast<uint32_t>(e.bytes.size());
    const auto name_len = static_cast<uint32_t>(e.name.size());
    // The fields a local header and its central directory header share.
    std::string common;
    put16(common, 0);  // flags
    put16(common, npz::kStored);  // method
    put16(common, 0);  // time
    put16(common, 0x21);  // date: 1980-01-01
    put32(common, crc);
    put32(common, size);  // compressed
    put32(common, size);  // uncompressed
    put16(common, name_len);
    put16(common, 0);  // extra field length
    std::string local;
    put32(local, npz::kLocalHeader);
    put16(local, 20);  // version needed: 2.0
    local += common;
    local += e.name;
    f.write(local);
    f.write(e.bytes);
    put32(central, npz::kCentralHeader);
    put16(central, 20);  // version made by
    put16(central, 20);  // version needed
    central += common;
    put16(central, 0);  // comment length
    put16(central, 0);  // disk
    put16(central, 0);  // internal attributes
    put32(central, 0);  // external attributes
    put32(central, offset);
    central += e.name;
    offset += static_cast<uint32_t>(local.size()) + size;
  }
  std::string end;
  put32(end, npz::kEndOfCentral);
  put16(end, 0);  // this disk
  put16(end, 0);  // the central directory's disk
  put16(end, static_cast<uint32_t>(entries_.size()));
  put16(end, static_cast<uint32_t>(entries_.size()));
  put32(end, static_cast<uint32_t>(central.size()));
  put32(end, offset);
  put16(end, 0);  // comment length
  f.write(central);
  f.write(end);
  f.commit();
}

}  // namespace mrac::formats
