#include "mrac/formats/c3d_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "mrac/formats/regular_file.hpp"

namespace mrac::formats {

namespace {

constexpr long long kBlock = 512;
constexpr int kMaxDims = 7;
// The parameter section's size is one byte of blocks (parameter-section byte 2): the chain must stay
// within 255 blocks of its start, which bounds the decoded parameters whatever the file's size.
constexpr long long kMaxParameterBlocks = 255;

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string trimBlanks(std::string s) {
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\0' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.pop_back();
  size_t a = 0;
  while (a < s.size() && (s[a] == ' ' || s[a] == '\0')) ++a;
  return s.substr(a);
}

/// Printable form of a name read from the file (control bytes as '?').
std::string printable(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f) c = '?';
  }
  return out;
}

/// Bounds-checked reads of the file's bytes in its processor's byte order and float format.
class Bytes {
 public:
  Bytes(const std::string& bytes, const std::string& source) : b_(bytes), source_(source) {}
  long long size() const { return static_cast<long long>(b_.size()); }
  [[noreturn]] void fail(long long offset, const std::string& what) const {
    throw MocapError(source_, 0, "byte " + std::to_string(offset) + ": " + what);
  }
  /// Fails unless [offset, offset + n) lies inside the file.
  void need(long long offset, long long n, const char* what) const {
    if (offset < 0 || n < 0 || offset > size() || n > size() - offset)
      fail(offset, std::string("the file ends (") + std::to_string(size()) + " bytes): expected " + what);
  }
  unsigned u8(long long o) const { return static_cast<unsigned char>(b_[static_cast<size_t>(o)]); }
  int s8(long long o) const { return static_cast<signed char>(b_[static_cast<size_t>(o)]); }
  void setProcessor(C3dProcessor p) { p_ = p; }
  C3dProcessor processor() const { return p_; }
  unsigned u16(long long o) const {
    return p_ == C3dProcessor::Mips ? (u8(o) << 8) | u8(o + 1) : u8(o) | (u8(o + 1) << 8);
  }
  int s16(long long o) const { return static_cast<std::int16_t>(static_cast<std::uint16_t>(u16(o))); }
  double f32(long long o) const {
    const unsigned char* p = reinterpret_cast<const unsigned char*>(b_.data()) + o;
    std::uint32_t w;
    if (p_ == C3dProcessor::Dec) {
      // VAX F-float: word 0 holds sign, exponent (bias 128) and the high fraction bits; value =
      // 0.1fff.. × 2^(e - 128). Exponent 0 is zero (with the sign bit: a reserved operand).
      w = (std::uint32_t{p[1]} << 24) | (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[3]} << 8) | p[2];
      const int e = static_cast<int>((w >> 23) & 0xffu);
      if (e == 0) return (w >> 31) ? std::numeric_limits<double>::quiet_NaN() : 0.0;
      const double mantissa = static_cast<double>((w & 0x7fffffu) | 0x800000u) / 16777216.0;  // [0.5, 1)
      const double v = std::ldexp(mantissa, e - 128);
      return (w >> 31) ? -v : v;
    }
    if (p_ == C3dProcessor::Mips)
      w = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
    else
      w = (std::uint32_t{p[3]} << 24) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[1]} << 8) | p[0];
    float f;
    std::memcpy(&f, &w, sizeof f);
    return f;
  }
  std::string text(long long o, long long n) const { return b_.substr(static_cast<size_t>(o), static_cast<size_t>(n)); }

 private:
  const std::string& b_;
  const std::string& source_;
  C3dProcessor p_ = C3dProcessor::Intel;
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

const char* typeName(int t) {
  switch (t) {
    case -1: return "char";
    case 1: return "byte";
    case 2: return "int16";
    case 4: return "float";
    default: return "?";
  }
}

class C3dParser {
 public:
  C3dParser(const std::string& bytes, const std::string& source, const C3dReadOptions& options)
      : b(bytes, source), opt(options) {
    m.source = source;
  }

  C3dMarkers run() {
    header();
    parameterSection();
    layout();
    points();
    fillGaps();
    return std::move(m);
  }

 private:
  Bytes b;
  const C3dReadOptions& opt;
  C3dMarkers m;
  long long param_start = 0, data_start = 0;
  std::vector<int> group_of;  // per parameter, its group id (resolved after the chain)

  // Header: the key and the parameter section's block; the processor type from there, then the rest.
  void header() {
    b.need(0, kBlock, "a 512-byte C3D header");
    if (b.u8(1) != 0x50)
      b.fail(1, "expected 0x50 (the C3D key: a C3D file starts with the parameter block number and 0x50), got " +
                    hex(b.u8(1)));
    const unsigned block = b.u8(0);
    if (block < 2) b.fail(0, "expected the parameter section's first block (2 or more), got " + std::to_string(block));
    param_start = (static_cast<long long>(block) - 1) * kBlock;
    if (param_start + 4 > b.size())
      b.fail(0, "the parameter section starts at block " + std::to_string(block) + " (byte " +
                    std::to_string(param_start) + "), past the end of the file (" + std::to_string(b.size()) +
                    " bytes)");
    const unsigned proc = b.u8(param_start + 3);
    if (proc < 84 || proc > 86)
      b.fail(param_start + 3,
             "expected the processor type 84 (Intel), 85 (DEC) or 86 (MIPS), got " + std::to_string(proc));
    b.setProcessor(static_cast<C3dProcessor>(proc));
    m.processor = b.processor();
  }

  static std::string hex(unsigned v) {
    static const char* d = "0123456789abcdef";
    return std::string("0x") + d[(v >> 4) & 15] + d[v & 15];
  }

  void parameterSection() {
    long long pos = param_start + 4;
    const long long section_end = std::min(b.size(), param_start + kMaxParameterBlocks * kBlock);
    std::vector<std::pair<int, std::string>> groups;  // id, name
    for (;;) {
      if (pos + 2 > section_end && section_end < b.size())
        b.fail(pos, "the parameter chain runs past the parameter section's largest size (255 blocks from byte " +
                        std::to_string(param_start) + "): expected its end (a zero name length or offset)");
      b.need(pos, 2, "a group or parameter (name length, group id)");
      const int name_len = b.s8(pos);
      if (name_len == 0) break;  // the end of the chain
      const int id = b.s8(pos + 1);
      if (id == 0) b.fail(pos + 1, "expected a non-zero group id (negative: a group, positive: a parameter)");
      const long long n = std::abs(name_len);
      b.need(pos + 2, n + 2, "the item's name and its offset to the next");
      const std::string name = upper(b.text(pos + 2, n));
      const long long link = pos + 2 + n;  // the offset word
      const int offset = b.s16(link);
      long long end = link + 2;  // where this item's own content ends (description aside)
      if (id < 0) {
        groups.emplace_back(-id, name);
      } else {
        C3dParameter p;
        p.name = name;
        p.locked = name_len < 0;
        p.offset = pos;
        b.need(end, 2, "the parameter's type and number of dimensions");
        p.type = b.s8(end);
        if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
          b.fail(end, "parameter " + printable(name) + ": expected the type -1 (char), 1 (byte), 2 (int16) or 4 " +
                          "(float), got " + std::to_string(p.type));
        const int nd = b.s8(end + 1);
        if (nd < 0 || nd > kMaxDims)
          b.fail(end + 1, "parameter " + printable(name) + ": expected 0 to 7 dimensions, got " + std::to_string(nd));
        end += 2;
        b.need(end, nd, "the parameter's dimensions");
        long long count = 1;  // ≤ 255^7: no overflow
        for (int k = 0; k < nd; ++k) {
          const int d = static_cast<int>(b.u8(end + k));
          p.dims.push_back(d);
          count *= d;
        }
        end += nd;
        const long long bytes = count * std::abs(p.type);
        if (bytes > section_end - end)
          b.fail(end, "parameter " + printable(name) + ": " + std::to_string(count) + " " + typeName(p.type) +
                          " values (dimensions " + dimsText(p.dims) + ") run past the end of the " +
                          (section_end < b.size()
                               ? "parameter section (255 blocks, byte " + std::to_string(section_end) + ")"
                               : "file (" + std::to_string(b.size()) + " bytes)"));
        decode(p, end, count);
        end += bytes;
        group_of.push_back(id);
        m.parameters.push_back(std::move(p));
      }
      if (offset == 0) break;  // the last item
      const long long next = link + offset;
      if (next < end)
        b.fail(link, "item " + printable(name) + ": the offset to the next item (" + std::to_string(offset) +
                         ") points backwards, to byte " + std::to_string(next) + ", before this item's end at byte " +
                         std::to_string(end) + " (the parameter chain must go forwards)");
      if (next >= b.size())
        b.fail(link, "item " + printable(name) + ": the offset to the next item (" + std::to_string(offset) +
                         ") points past the end of the file, to byte " + std::to_string(next));
      pos = next;
    }
    for (size_t k = 0; k < m.parameters.size(); ++k)
      for (const auto& [gid, gname] : groups)
        if (gid == group_of[k]) m.parameters[k].group = gname;
  }

  static std::string dimsText(const std::vector<int>& dims) {
    std::string s = "[";
    for (size_t k = 0; k < dims.size(); ++k) s += (k ? " " : "") + std::to_string(dims[k]);
    return s + "]";
  }

  void decode(C3dParameter& p, long long o, long long count) const {
    if (p.type == -1) {
      // Strings: the first dimension is the length, the rest count them.
      if (p.dims.empty()) {
        p.strings.push_back(trimBlanks(b.text(o, count)));
        return;
      }
      const long long len = p.dims[0];
      if (len == 0) return;
      const long long n = count / len;
      p.strings.reserve(static_cast<size_t>(n));
      for (long long k = 0; k < n; ++k) p.strings.push_back(trimBlanks(b.text(o + k * len, len)));
      return;
    }
    p.numbers.resize(static_cast<size_t>(count));
    for (long long k = 0; k < count; ++k) {
      double v = 0;
      if (p.type == 1) v = b.u8(o + k);
      if (p.type == 2) v = b.s16(o + 2 * k);
      if (p.type == 4) v = b.f32(o + 4 * k);
      p.numbers[static_cast<size_t>(k)] = v;
    }
  }

  const C3dParameter* param(const char* group, const char* name) const { return m.parameter(group, name); }

  /// A scalar number parameter (the first value), or `fallback` when absent or empty.
  double number(const char* group, const char* name, double fallback, bool unsigned16 = false) const {
    const C3dParameter* p = param(group, name);
    if (!p || p->numbers.empty()) return fallback;
    double v = p->numbers[0];
    if (unsigned16 && p->type == 2 && v < 0) v += 65536;  // counts past 32767 written as int16
    return v;
  }

  // A count or block number from a parameter that may be stored as a float: a whole number within
  // ±2³¹, else the file is refused (a float beyond long long's range cannot even be converted).
  long long wholeNumber(const char* group, const char* name, long long fallback, bool unsigned16 = false) const {
    const C3dParameter* p = param(group, name);
    if (!p || p->numbers.empty()) return fallback;
    const double v = number(group, name, 0, unsigned16);
    if (!std::isfinite(v) || v != std::floor(v) || std::abs(v) > 2147483647.0)
      b.fail(p->offset, std::string(group) + ":" + name + " is " + std::to_string(v) + ": expected a whole number");
    return static_cast<long long>(v);
  }

  // Counts, rate, scale, units, frames, data start and the analog samples to skip.
  void layout() {
    m.num_markers = static_cast<int>(b.u16(2));
    if (const C3dParameter* used = param("POINT", "USED"); used && !used->numbers.empty()) {
      const long long u = wholeNumber("POINT", "USED", 0, true);
      if (u != m.num_markers)
        b.fail(used->offset, "POINT:USED is " + std::to_string(u) + ", the header (byte 2) says " +
                                 std::to_string(m.num_markers) + " points: expected the same count");
    }
    if (m.num_markers == 0) b.fail(2, "expected at least one 3-D point (the header's point count is 0)");

    m.scale = number("POINT", "SCALE", b.f32(12));
    const C3dParameter* scale_p = param("POINT", "SCALE");
    const long long scale_at = scale_p ? scale_p->offset : 12;
    if (!std::isfinite(m.scale) || m.scale == 0.0)
      b.fail(scale_at, "expected a finite, non-zero POINT:SCALE (> 0: int16 storage, < 0: float), got " + num(m.scale));
    m.float_storage = m.scale < 0;

    m.rate = number("POINT", "RATE", b.f32(20));
    const C3dParameter* rate_p = param("POINT", "RATE");
    if (!std::isfinite(m.rate) || m.rate <= 0 || m.rate > 1e6)
      b.fail(rate_p ? rate_p->offset : 20,
             "expected a positive frame rate (POINT:RATE, Hz, at most 1e6), got " + num(m.rate));

    const C3dParameter* units = param("POINT", "UNITS");
    m.units = units && !units->strings.empty() ? units->strings[0] : "mm";
    if (opt.metres_per_unit > 0) {
      m.metres_per_unit = opt.metres_per_unit;
    } else {
      std::string u = m.units;
      for (char& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (u == "mm" || u.empty())
        m.metres_per_unit = 0.001;
      else if (u == "cm")
        m.metres_per_unit = 0.01;
      else if (u == "m")
        m.metres_per_unit = 1.0;
      else if (u == "in" || u == "inch" || u == "inches")
        m.metres_per_unit = 0.0254;
      else
        b.fail(units->offset, "POINT:UNITS is \"" + printable(m.units) +
                                  "\": expected mm, cm, m or in (or give the unit as an option)");
    }

    // Frames: the header's 16-bit numbers, or TRIAL's 32-bit ones (two words, low first).
    m.first_frame = b.u16(6);
    m.last_frame = b.u16(8);
    long long frames_at = 6;
    const C3dParameter* s = param("TRIAL", "ACTUAL_START_FIELD");
    const C3dParameter* e = param("TRIAL", "ACTUAL_END_FIELD");
    if (s && e && s->type == 2 && e->type == 2 && s->numbers.size() >= 2 && e->numbers.size() >= 2) {
      auto u32 = [](const C3dParameter* p) {
        auto w = [&](size_t k) {
          return static_cast<long long>(static_cast<std::uint16_t>(static_cast<int>(p->numbers[k])));
        };
        return w(0) | (w(1) << 16);
      };
      m.first_frame = u32(s);
      m.last_frame = u32(e);
      frames_at = s->offset;
    }
    if (m.last_frame < m.first_frame)
      b.fail(frames_at, "the last frame (" + std::to_string(m.last_frame) + ") is before the first (" +
                            std::to_string(m.first_frame) + "): expected first <= last");
    const long long frames = m.last_frame - m.first_frame + 1;

    // Analog samples per frame: ANALOG:USED channels × samples per point frame.
    const long long header_analog = b.u16(4);
    long long ratio = b.u16(18);
    const C3dParameter* used = param("ANALOG", "USED");
    long long analog = header_analog;
    if (used && !used->numbers.empty()) {
      const long long channels = wholeNumber("ANALOG", "USED", 0, true);
      if (channels < 0) b.fail(used->offset, "expected a non-negative ANALOG:USED");
      if (ratio == 0 && channels > 0) {
        const double ar = number("ANALOG", "RATE", 0);
        const double q = ar / m.rate;  // samples per point frame; a huge or NaN ratio stays 0
        if (std::isfinite(q) && q > 0 && q < 65536) ratio = std::lround(q);
      }
      if (channels * ratio != header_analog)
        b.fail(4, "the header says " + std::to_string(header_analog) + " analog samples per frame, ANALOG:USED (" +
                      std::to_string(channels) + ") × samples per frame (" + std::to_string(ratio) + ", byte 18) is " +
                      std::to_string(channels * ratio) + ": expected them to agree");
      m.analog_channels = static_cast<int>(channels);
    } else {
      m.analog_channels = ratio > 0 ? static_cast<int>(header_analog / ratio) : static_cast<int>(header_analog);
    }
    m.analog_ratio = static_cast<int>(ratio);

    long long block = b.u16(16);
    long long block_at = 16;
    if (block == 0) {
      block = wholeNumber("POINT", "DATA_START", 0, true);
      if (const C3dParameter* ds = param("POINT", "DATA_START")) block_at = ds->offset;
    }
    if (block < 2)
      b.fail(block_at, "expected the data section's first block (2 or more), got " + std::to_string(block));
    data_start = (block - 1) * kBlock;
    if (data_start > b.size())
      b.fail(block_at, "the data section starts at block " + std::to_string(block) + " (byte " +
                           std::to_string(data_start) + "), past the end of the file (" + std::to_string(b.size()) +
                           " bytes)");

    const long long word = m.float_storage ? 4 : 2;
    frame_bytes = (4LL * m.num_markers + analog) * word;
    point_bytes = 4LL * m.num_markers * word;
    const long long have = b.size() - data_start;
    if (frames > have / frame_bytes)
      b.fail(data_start, "the file is truncated: " + std::to_string(frames) + " frames (" +
                             std::to_string(m.first_frame) + " to " + std::to_string(m.last_frame) + ") of " +
                             std::to_string(frame_bytes) + " bytes need " + std::to_string(frames * frame_bytes) +
                             " bytes from here, the file has " + std::to_string(have));
    m.num_frames = static_cast<int>(frames);  // ≤ file size / 8

    // Labels: LABELS, LABELS2, LABELS3, ...
    m.labels.reserve(static_cast<size_t>(m.num_markers));
    for (int k = 1; static_cast<int>(m.labels.size()) < m.num_markers; ++k) {
      const std::string name = k == 1 ? "LABELS" : "LABELS" + std::to_string(k);
      const C3dParameter* p = param("POINT", name.c_str());
      if (!p) break;
      for (const std::string& l : p->strings) {
        if (static_cast<int>(m.labels.size()) == m.num_markers) break;
        m.labels.push_back(l);
      }
    }
    for (int k = static_cast<int>(m.labels.size()); k < m.num_markers; ++k)
      m.labels.push_back("POINT" + std::to_string(k + 1));
  }

  long long frame_bytes = 0, point_bytes = 0;

  void points() {
    const size_t n = static_cast<size_t>(m.num_frames) * static_cast<size_t>(m.num_markers);
    m.positions.assign(n, Vec3::Zero());
    m.state.assign(n, C3dPoint::Missing);
    const double mpu = m.metres_per_unit;
    const double s = m.float_storage ? mpu : m.scale * mpu;
    size_t k = 0;
    for (int f = 0; f < m.num_frames; ++f) {
      long long o = data_start + f * frame_bytes;
      for (int p = 0; p < m.num_markers; ++p, ++k) {
        double x, y, z, r;
        if (m.float_storage) {
          x = b.f32(o), y = b.f32(o + 4), z = b.f32(o + 8), r = b.f32(o + 12);
          o += 16;
        } else {
          x = b.s16(o), y = b.s16(o + 2), z = b.s16(o + 4), r = b.s16(o + 6);
          o += 8;
        }
        const Vec3 v(x * s, y * s, z * s);
        if (!(r >= 0) || !v.allFinite()) continue;  // negative (or NaN) residual: not seen
        m.positions[k] = v;
        m.state[k] = C3dPoint::Measured;
      }
    }
  }

  void fillGaps() {
    const int nm = m.num_markers;
    const double g = opt.max_gap_seconds * m.rate;
    m.max_gap_frames = std::isfinite(g) && g > 0 ? static_cast<int>(std::min(1e9, std::floor(g + 1e-9))) : 0;
    m.interpolated.assign(static_cast<size_t>(nm), 0);
    m.missing.assign(static_cast<size_t>(nm), 0);
    auto at = [&](int f, int p) { return static_cast<size_t>(f) * static_cast<size_t>(nm) + static_cast<size_t>(p); };
    for (int p = 0; p < nm; ++p) {
      int last_seen = -1;
      for (int f = 0; f < m.num_frames; ++f) {
        if (m.state[at(f, p)] == C3dPoint::Missing) continue;
        const int gap = f - last_seen - 1;
        if (last_seen >= 0 && gap > 0 && gap <= m.max_gap_frames) {
          const Vec3 a = m.positions[at(last_seen, p)], c = m.positions[at(f, p)];
          for (int q = last_seen + 1; q < f; ++q) {
            const double t = static_cast<double>(q - last_seen) / static_cast<double>(f - last_seen);
            m.positions[at(q, p)] = a + t * (c - a);
            m.state[at(q, p)] = C3dPoint::Interpolated;
          }
          m.interpolated[static_cast<size_t>(p)] += gap;
        }
        last_seen = f;
      }
      for (int f = 0; f < m.num_frames; ++f)
        if (m.state[at(f, p)] == C3dPoint::Missing) ++m.missing[static_cast<size_t>(p)];
    }
  }
};

bool iequalsStr(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k)
    if (std::toupper(static_cast<unsigned char>(a[k])) != std::toupper(static_cast<unsigned char>(b[k]))) return false;
  return true;
}

}  // namespace

const char* processorName(C3dProcessor p) {
  switch (p) {
    case C3dProcessor::Intel: return "Intel";
    case C3dProcessor::Dec: return "DEC";
    case C3dProcessor::Mips: return "MIPS";
  }
  return "?";
}

int C3dMarkers::markerIndex(const std::string& label) const {
  for (size_t k = 0; k < labels.size(); ++k)
    if (labels[k] == label) return static_cast<int>(k);
  return -1;
}

const C3dParameter* C3dMarkers::parameter(const std::string& group, const std::string& name) const {
  for (const C3dParameter& p : parameters)
    if (iequalsStr(p.group, group) && iequalsStr(p.name, name)) return &p;
  return nullptr;
}

long long C3dMarkers::interpolatedCount() const {
  long long n = 0;
  for (int c : interpolated) n += c;
  return n;
}

C3dMarkers readC3dBytes(const std::string& bytes, const std::string& source, const C3dReadOptions& options) {
  return C3dParser(bytes, source, options).run();
}

C3dMarkers readC3dFile(const std::string& path, const C3dReadOptions& options) {
  std::string bytes, error;
  if (!readRegularFile(path, options.max_file_bytes, bytes, error)) throw MocapError(path, 0, error);
  return readC3dBytes(bytes, path, options);
}

}  // namespace mrac::formats
