#include "mrac/formats/npz_reader.hpp"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "mrac/formats/npz_format.hpp"
#include "mrac/formats/regular_file.hpp"

namespace mrac::formats {

using npz::get16;
using npz::get32;
using npz::get64;

size_t NpyArray::size() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

std::string NpyArray::shapeText() const {
  std::string s = "(";
  for (size_t k = 0; k < shape.size(); ++k) s += (k ? ", " : "") + std::to_string(shape[k]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

namespace {

// The .npy header dict: a Python literal {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }.
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& where) : s_(text), where_(where) {}

  void parse(std::string& descr, bool& fortran, std::vector<size_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    skip();
    expect('{');
    for (;;) {
      skip();
      if (peek() == '}') break;
      const std::string key = literal();
      skip();
      expect(':');
      skip();
      if (key == "descr") {
        if (peek() != '\'' && peek() != '"')
          fail("'descr' is not a plain dtype string (a structured or object dtype is not read)");
        descr = literal();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = boolean();
        have_order = true;
      } else if (key == "shape") {
        shape = tuple();
        have_shape = true;
      } else {
        fail("unexpected key '" + key + "'");
      }
      skip();
      if (peek() == ',') ++at_;
    }
    ++at_;
    skip();
    if (at_ != s_.size()) fail("text after the dict");
    if (!have_descr || !have_order || !have_shape)
      fail(std::string("the header lacks '") + (!have_descr ? "descr" : !have_order ? "fortran_order" : "shape") + "'");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw MocapError(where_, 0, "npy header: " + what + " (at character " + std::to_string(at_) + ")");
  }
  char peek() const { return at_ < s_.size() ? s_[at_] : '\0'; }
  void skip() {
    while (at_ < s_.size() && (s_[at_] == ' ' || s_[at_] == '\n' || s_[at_] == '\t' || s_[at_] == '\r')) ++at_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++at_;
  }
  std::string literal() {
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string");
    const size_t end = s_.find(q, at_ + 1);
    if (end == std::string::npos) fail("unterminated string");
    std::string v = s_.substr(at_ + 1, end - at_ - 1);
    at_ = end + 1;
    return v;
  }
  bool boolean() {
    if (s_.compare(at_, 4, "True") == 0) return at_ += 4, true;
    if (s_.compare(at_, 5, "False") == 0) return at_ += 5, false;
    fail("expected True or False");
  }
  std::vector<size_t> tuple() {
    expect('(');
    std::vector<size_t> dims;
    for (;;) {
      skip();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("expected a dimension (a whole number)");
      size_t d = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        if (d > (std::numeric_limits<size_t>::max() - 9) / 10) fail("a dimension too large");
        d = d * 10 + static_cast<size_t>(s_[at_++] - '0');
      }
      if (peek() == 'L') ++at_;  // Python 2 longs
      dims.push_back(d);
      if (dims.size() > 32) fail("more than 32 dimensions");
      skip();
      if (peek() == ',') {
        ++at_;
      } else if (peek() != ')') {
        fail("expected ',' or ')' in the shape");
      }
    }
    ++at_;
    return dims;
  }

  const std::string& s_;
  const std::string& where_;
  size_t at_ = 0;
};

std::string utf8(uint32_t cp) {
  std::string s;
  if (cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) cp = 0xfffd;
  if (cp < 0x80) {
    s += static_cast<char>(cp);
  } else if (cp < 0x800) {
    s += static_cast<char>(0xc0 | (cp >> 6));
    s += static_cast<char>(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    s += static_cast<char>(0xe0 | (cp >> 12));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    s += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    s += static_cast<char>(0xf0 | (cp >> 18));
    s += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    s += static_cast<char>(0x80 | (cp & 0x3f));
  }
  return s;
}

// The element at `p` of a numeric dtype, as double.
double element(const unsigned char* p, char kind, size_t width, bool big) {
  unsigned char b[8];
  for (size_t i = 0; i < width; ++i) b[i] = p[big ? width - 1 - i : i];  // little-endian now
  uint64_t u = 0;
  for (size_t i = 0; i < width; ++i) u |= static_cast<uint64_t>(b[i]) << (8 * i);
  switch (kind) {
    case 'b': return u != 0 ? 1.0 : 0.0;
    case 'u': return static_cast<double>(u);
    case 'i': {
      if (width < 8 && (u >> (8 * width - 1)) != 0) u |= ~uint64_t{0} << (8 * width);  // sign extension
      return static_cast<double>(static_cast<int64_t>(u));
    }
    default: {
      if (width == 4) {
        const auto bits = static_cast<uint32_t>(u);
        float f;
        std::memcpy(&f, &bits, 4);
        return f;
      }
      double d;
      std::memcpy(&d, &u, 8);
      return d;
    }
  }
}

}  // namespace

NpyArray parseNpy(const std::string& bytes, const std::string& where) {
  auto fail = [&](const std::string& what) -> void { throw MocapError(where, 0, what); };
  if (bytes.size() < 10 || bytes.compare(0, 6, npz::npyMagic()) != 0) fail("not a .npy array (no \\x93NUMPY magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  if (major < 1 || major > 3)
    fail("npy format version " + std::to_string(major) + "." + std::to_string(static_cast<unsigned char>(bytes[7])) +
         " (1.0, 2.0 and 3.0 are read)");
  const size_t len_bytes = major == 1 ? 2 : 4;
  if (bytes.size() < 8 + len_bytes) fail("npy header length cut short");
  const size_t header_len = major == 1 ? get16(&bytes[8]) : get32(&bytes[8]);
  const size_t data_at = 8 + len_bytes + header_len;
  if (header_len > bytes.size() || data_at > bytes.size())
    fail("npy header of " + std::to_string(header_len) + " bytes runs past the " + std::to_string(bytes.size()) +
         " bytes of the array");
  NpyArray a;
  bool fortran = false;
  HeaderParser(bytes.substr(8 + len_bytes, header_len), where).parse(a.descr, fortran, a.shape);
  // dtype: byte order ('<', '>', '|'), kind, width.
  const std::string& d = a.descr;
  if (d.size() >= 2 && d[1] == 'O') fail("dtype '" + d + "': an object array (a pickle) is not read");
  if (d.size() < 3 || (d[0] != '<' && d[0] != '>' && d[0] != '|') ||
      !std::all_of(d.begin() + 2, d.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    fail("dtype '" + d + "' is not read (expected bool, int, uint, float32/64 or a fixed-width string)");
  a.kind = d[1];
  const bool big = d[0] == '>';
  if (d.size() > 12) fail("dtype '" + d + "': width too large");
  const size_t width = std::stoul(d.substr(2));
  const bool ok = (a.kind == 'f' && (width == 4 || width == 8)) ||
                  ((a.kind == 'i' || a.kind == 'u') && (width == 1 || width == 2 || width == 4 || width == 8)) ||
                  (a.kind == 'b' && width == 1) || ((a.kind == 'U' || a.kind == 'S') && width >= 1);
  if (!ok) fail("dtype '" + d + "' is not read (expected bool, int, uint, float32/64 or a fixed-width string)");
  const size_t item = a.kind == 'U' ? 4 * width : width;
  if (a.kind == 'U' && width > (std::numeric_limits<size_t>::max() / 4)) fail("dtype '" + d + "': width too large");
  size_t n = 1;
  for (size_t dim : a.shape) {
    if (dim != 0 && n > std::numeric_limits<size_t>::max() / dim) fail("shape " + a.shapeText() + " overflows");
    n *= dim;
  }
  if (n != 0 && item > std::numeric_limits<size_t>::max() / n) fail("shape " + a.shapeText() + " overflows");
  if (bytes.size() - data_at != n * item)
    fail("shape " + a.shapeText() + " of '" + d + "' needs " + std::to_string(n) + " × " + std::to_string(item) +
         " bytes of data, the array holds " + std::to_string(bytes.size() - data_at));
  // Fortran order: element k of the file is the multi-index with the first dimension fastest.
  std::vector<size_t> c_index(fortran && a.shape.size() > 1 ? n : 0);
  if (!c_index.empty()) {
    std::vector<size_t> idx(a.shape.size(), 0);
    for (size_t k = 0; k < n; ++k) {
      size_t c = 0;
      for (size_t dim = 0; dim < a.shape.size(); ++dim) c = c * a.shape[dim] + idx[dim];
      c_index[k] = c;
      for (size_t dim = 0; dim < a.shape.size() && ++idx[dim] == a.shape[dim]; ++dim) idx[dim] = 0;
    }
  }
  auto at = [&](size_t k) { return c_index.empty() ? k : c_index[k]; };
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + data_at);
  if (a.numeric()) {
    a.numbers.resize(n);
    for (size_t k = 0; k < n; ++k) a.numbers[at(k)] = element(p + k * item, a.kind, width, big);
  } else {
    a.strings.resize(n);
    for (size_t k = 0; k < n; ++k) {
      std::string s;
      const unsigned char* e = p + k * item;
      for (size_t c = 0; c < width; ++c) {
        if (a.kind == 'S') {
          s += static_cast<char>(e[c]);
        } else {
          const unsigned char* q = e + 4 * c;
          const uint32_t cp = big ? (uint32_t{q[0]} << 24 | uint32_t{q[1]} << 16 | uint32_t{q[2]} << 8 | q[3])
                                  : (uint32_t{q[3]} << 24 | uint32_t{q[2]} << 16 | uint32_t{q[1]} << 8 | q[0]);
          if (cp == 0) break;
          s += utf8(cp);
        }
      }
      while (!s.empty() && s.back() == '\0') s.pop_back();
      a.strings[at(k)] = s;
    }
  }
  return a;
}

NpzArchive NpzArchive::fromFile(const std::string& path, const NpzReadOptions& options) {
  std::string bytes, error;
  if (!readRegularFile(path, options.max_file_bytes, bytes, error)) throw MocapError(path, 0, error);
  return fromBytes(std::move(bytes), path, options);
}

NpzArchive NpzArchive::fromBytes(std::string bytes, const std::string& source, const NpzReadOptions& options) {
  NpzArchive z;
  z.source_ = source;
  z.options_ = options;
  z.bytes_ = std::move(bytes);
  const std::string& b = z.bytes_;
  auto fail = [&](size_t at, const std::string& what) -> void {
    throw MocapError(source, 0, "byte " + std::to_string(at) + ": " + what);
  };
  if (b.size() >= 6 && b.compare(0, 6, npz::npyMagic()) == 0)
    throw MocapError(source, 0, "a single .npy array, not an .npz archive of named arrays");
  if (b.size() < npz::kEndOfCentralBytes) fail(0, "not a zip archive (" + std::to_string(b.size()) + " bytes)");
  // The end of central directory record: the last signature within the final 22 + 65535 bytes.
  size_t end = std::string::npos;
  const size_t lowest = b.size() > npz::kEndOfCentralBytes + 0xffff ? b.size() - npz::kEndOfCentralBytes - 0xffff : 0;
  for (size_t at = b.size() - npz::kEndOfCentralBytes + 1; at-- > lowest;)
    if (get32(&b[at]) == npz::kEndOfCentral) {
      end = at;
      break;
    }
  if (end == std::string::npos) fail(0, "not a zip archive (no end of central directory record)");
  const uint32_t disk = get16(&b[end + 4]), cd_disk = get16(&b[end + 6]);
  const uint32_t count = get16(&b[end + 10]);
  const uint64_t cd_size = get32(&b[end + 12]), cd_offset = get32(&b[end + 16]);
  if (disk != 0 || cd_disk != 0) fail(end, "a multi-disk zip archive is not read");
  if (count == 0xffff || cd_size == 0xffffffffu || cd_offset == 0xffffffffu)
    fail(end, "a ZIP64 archive (65535 arrays or 4 GiB and more) is not read");
  if (cd_offset > end || cd_size > end - cd_offset)
    fail(end, "the central directory (" + std::to_string(cd_size) + " bytes at " + std::to_string(cd_offset) +
                  ") runs past the end record");
  size_t at = static_cast<size_t>(cd_offset);
  for (uint32_t k = 0; k < count; ++k) {
    if (at + npz::kCentralHeaderBytes > cd_offset + cd_size || get32(&b[at]) != npz::kCentralHeader)
      fail(at, "central directory entry " + std::to_string(k + 1) + " of " + std::to_string(count) + " missing");
    Member m;
    const uint32_t flags = get16(&b[at + 8]);
    m.method = static_cast<uint16_t>(get16(&b[at + 10]));
    m.crc = get32(&b[at + 16]);
    m.compressed = get32(&b[at + 20]);
    m.uncompressed = get32(&b[at + 24]);
    const size_t name_len = get16(&b[at + 28]), extra_len = get16(&b[at + 30]), comment_len = get16(&b[at + 32]);
    m.header_offset = get32(&b[at + 42]);
    const size_t next = at + npz::kCentralHeaderBytes + name_len + extra_len + comment_len;
    if (next > cd_offset + cd_size) fail(at, "central directory entry " + std::to_string(k + 1) + " runs past it");
    m.name = b.substr(at + npz::kCentralHeaderBytes, name_len);
    if (flags & 1u) fail(at, "member '" + m.name + "' is encrypted");
    // ZIP64 extended information (id 1): the 64-bit values of the fields written as 0xffffffff, in order.
    for (size_t e = at + npz::kCentralHeaderBytes + name_len, e_end = e + extra_len; e + 4 <= e_end;) {
      const uint32_t id = get16(&b[e]), len = get16(&b[e + 2]);
      if (e + 4 + len > e_end) fail(e, "member '" + m.name + "': extra field runs past its entry");
      if (id == 1) {
        size_t f = e + 4;
        for (uint64_t* v : {&m.uncompressed, &m.compressed, &m.header_offset})
          if (*v == 0xffffffffu) {
            if (f + 8 > e + 4 + len) fail(e, "member '" + m.name + "': ZIP64 field cut short");
            *v = get64(&b[f]);
            f += 8;
          }
      }
      e += 4 + len;
    }
    z.members_.push_back(m);
    at = next;
  }
  return z;
}

std::vector<std::string> NpzArchive::names() const {
  std::vector<std::string> v;
  for (const Member& m : members_) {
    const size_t n = m.name.size();
    v.push_back(n > 4 && m.name.compare(n - 4, 4, ".npy") == 0 ? m.name.substr(0, n - 4) : m.name);
  }
  return v;
}

const NpzArchive::Member* NpzArchive::find(const std::string& name) const {
  for (const Member& m : members_)
    if (m.name == name + ".npy") return &m;
  return nullptr;
}

NpyArray NpzArchive::array(const std::string& name) const {
  const Member* m = find(name);
  if (!m) throw MocapError(source_, 0, "no array '" + name + "'");
  const std::string where = source_ + ": " + m->name;
  auto fail = [&](uint64_t at, const std::string& what) -> void {
    throw MocapError(source_, 0, "member " + m->name + ": byte " + std::to_string(at) + ": " + what);
  };
  const std::string& b = bytes_;
  const uint64_t h = m->header_offset;
  if (h > b.size() || b.size() - h < npz::kLocalHeaderBytes || get32(&b[h]) != npz::kLocalHeader)
    fail(h, "no local file header there");
  const uint64_t data = h + npz::kLocalHeaderBytes + get16(&b[h + 26]) + get16(&b[h + 28]);
  if (data > b.size() || m->compressed > b.size() - data)
    fail(h, "its " + std::to_string(m->compressed) + " bytes run past the end of the file");
  if (m->uncompressed > options_.max_member_bytes || m->uncompressed > 0xffffffffu)
    fail(h, std::to_string(m->uncompressed) + " bytes inflated, more than the limit of " +
                std::to_string(options_.max_member_bytes));
  std::string out;
  if (m->method == npz::kStored) {
    if (m->compressed != m->uncompressed)
      fail(h, "stored, yet its sizes differ (" + std::to_string(m->compressed) + " and " +
                  std::to_string(m->uncompressed) + ")");
    out = b.substr(static_cast<size_t>(data), static_cast<size_t>(m->compressed));
  } else if (m->method == npz::kDeflated) {
    if (m->uncompressed > 1032 * m->compressed + 1024)  // deflate cannot expand more
      fail(h, "claims " + std::to_string(m->uncompressed) + " bytes from " + std::to_string(m->compressed) +
                  " deflated (more than deflate's 1032:1)");
    out.resize(static_cast<size_t>(m->uncompressed));
    z_stream s{};
    if (inflateInit2(&s, -MAX_WBITS) != Z_OK) fail(h, "zlib cannot start inflating");
    s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(b.data() + data));
    s.avail_in = static_cast<uInt>(m->compressed);
    s.next_out = reinterpret_cast<Bytef*>(out.empty() ? nullptr : &out[0]);
    s.avail_out = static_cast<uInt>(out.size());
    const int r = inflate(&s, Z_FINISH);
    const uLong produced = s.total_out;
    inflateEnd(&s);
    if (r != Z_STREAM_END || produced != m->uncompressed)
      fail(h, "deflate data broken or of another size than the " + std::to_string(m->uncompressed) +
                  " bytes declared (zlib: " + std::to_string(r) + ", " + std::to_string(produced) + " bytes)");
  } else {
    fail(h, "compression method " + std::to_string(m->method) + " (stored and deflate are read)");
  }
  const uint32_t crc = npz::crc32Of(out.data(), out.size());
  if (crc != m->crc) fail(h, "CRC-32 mismatch (the archive is damaged)");
  NpyArray a = parseNpy(out, where);
  a.name = name;
  return a;
}

}  // namespace mrac::formats
