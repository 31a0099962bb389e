// A small C3D writer for the tests (test_c3d.cpp) and the fuzz seeds: header, parameter section
// (POINT, ANALOG, TRIAL groups, optional extra parameters) and 3-D point data in any of the storage
// formats the reader takes (Intel / DEC / MIPS, int16 / float), with analog samples after the points.
// Written from the C3D user guide independently of the reader (formats/mrac/formats/c3d_reader.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mrac::test {

struct C3dPointSample {
  double x = 0, y = 0, z = 0;  // file units (int16 storage: rounded to multiples of the scale)
  double residual = 0;  // < 0: not seen
};

struct C3dWriteSpec {
  int processor = 84;  // 84 Intel, 85 DEC, 86 MIPS
  bool floats = false;  // float storage (POINT:SCALE written negative)
  double scale = 0.1;  // |POINT:SCALE|
  double rate = 100.0;
  std::string units = "mm";
  int first_frame = 1;
  std::vector<std::string> labels;  // POINT:LABELS (and LABELS2 beyond `labels_split`)
  int labels_split = -1;  // ≥ 0: labels from this index go to POINT:LABELS2
  std::vector<std::vector<C3dPointSample>> frames;  // frames × points
  int analog_channels = 0, analog_ratio = 0;  // analog samples per frame = channels × ratio
  bool write_point_used = true;
  struct Extra {
    std::string group, name;
    int type;  // -1, 1, 2, 4
    std::vector<int> dims;
    std::vector<double> numbers;
    std::string text;  // char data
  };
  std::vector<Extra> extra;  // more parameters (in the POINT group unless `group` names another)
};

class C3dBytes {
 public:
  explicit C3dBytes(int processor) : proc_(processor) {}
  std::string out;
  void u8(unsigned v) { out.push_back(static_cast<char>(v & 0xff)); }
  void i16(int v) {
    const std::uint16_t w = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
    if (proc_ == 86) {
      u8(w >> 8);
      u8(w);
    } else {
      u8(w);
      u8(w >> 8);
    }
  }
  void f32(double v) {
    if (proc_ == 85) {
      // VAX F-float: v = ±0.1f × 2^(e-128), bits sign | e (8) | f (23) across two little-endian words,
      // the word holding the sign first.
      std::uint32_t w = 0;
      if (v != 0) {
        int e = 0;
        double m = std::frexp(std::abs(v), &e);  // [0.5, 1)
        auto frac = static_cast<std::uint32_t>(std::llround(m * 16777216.0));
        if (frac == 16777216u) {
          frac = 8388608u;
          ++e;
        }
        w = (v < 0 ? 0x80000000u : 0u) | (static_cast<std::uint32_t>(e + 128) << 23) | (frac & 0x7fffffu);
      }
      u8(w >> 16);
      u8(w >> 24);
      u8(w);
      u8(w >> 8);
      return;
    }
    const float f = static_cast<float>(v);
    std::uint32_t w;
    std::memcpy(&w, &f, sizeof w);
    if (proc_ == 86) {
      u8(w >> 24);
      u8(w >> 16);
      u8(w >> 8);
      u8(w);
    } else {
      u8(w);
      u8(w >> 8);
      u8(w >> 16);
      u8(w >> 24);
    }
  }
  void pad(size_t to) { out.resize(to, '\0'); }

 private:
  int proc_;
};

/// The C3D file's bytes.
inline std::string writeC3d(const C3dWriteSpec& s) {
  const int points = s.frames.empty() ? static_cast<int>(s.labels.size()) : static_cast<int>(s.frames[0].size());
  const int nframes = static_cast<int>(s.frames.size());
  const int analog = s.analog_channels * s.analog_ratio;
  const double scale = s.floats ? -s.scale : s.scale;

  // Parameter section, from block 2.
  C3dBytes p(s.processor);
  p.u8(1);
  p.u8(0x50);
  p.u8(0);  // blocks: patched below
  p.u8(static_cast<unsigned>(s.processor));
  auto group = [&](int id, const std::string& name) {
    p.u8(static_cast<unsigned>(name.size()));
    p.u8(static_cast<unsigned>(-id));
    p.out += name;
    p.i16(3);  // the offset word, the description length
    p.u8(0);
  };
  auto param = [&](int gid, const std::string& name, int type, const std::vector<int>& dims,
                   const std::vector<double>& numbers, const std::string& text) {
    p.u8(static_cast<unsigned>(name.size()));
    p.u8(static_cast<unsigned>(gid));
    p.out += name;
    size_t count = 1;
    for (int d : dims) count *= static_cast<size_t>(d);
    const size_t data = count * static_cast<size_t>(std::abs(type));
    p.i16(static_cast<int>(2 + 2 + dims.size() + data + 1));
    p.u8(static_cast<unsigned>(type));
    p.u8(static_cast<unsigned>(dims.size()));
    for (int d : dims) p.u8(static_cast<unsigned>(d));
    for (size_t k = 0; k < count; ++k) {
      if (type == -1) p.u8(k < text.size() ? static_cast<unsigned char>(text[k]) : ' ');
      if (type == 1) p.u8(static_cast<unsigned>(numbers[k]));
      if (type == 2) p.i16(static_cast<int>(numbers[k]));
      if (type == 4) p.f32(numbers[k]);
    }
    p.u8(0);  // description length
  };
  auto strings = [&](int gid, const std::string& name, const std::vector<std::string>& v, size_t width) {
    std::string t;
    for (const std::string& x : v) t += x + std::string(width - x.size(), ' ');
    param(gid, name, -1, {static_cast<int>(width), static_cast<int>(v.size())}, {}, t);
  };
  group(1, "POINT");
  group(2, "ANALOG");
  group(3, "TRIAL");
  if (s.write_point_used) param(1, "USED", 2, {}, {static_cast<double>(points)}, "");
  param(1, "SCALE", 4, {}, {scale}, "");
  param(1, "RATE", 4, {}, {s.rate}, "");
  param(1, "FRAMES", 2, {}, {static_cast<double>(nframes)}, "");
  param(1, "UNITS", -1, {static_cast<int>(s.units.size())}, {}, s.units);
  std::vector<std::string> l1 = s.labels, l2;
  if (s.labels_split >= 0) {
    l1.assign(s.labels.begin(), s.labels.begin() + s.labels_split);
    l2.assign(s.labels.begin() + s.labels_split, s.labels.end());
  }
  strings(1, "LABELS", l1, 8);
  if (!l2.empty()) strings(1, "LABELS2", l2, 8);
  param(2, "USED", 2, {}, {static_cast<double>(s.analog_channels)}, "");
  param(2, "RATE", 4, {}, {s.rate * s.analog_ratio}, "");
  for (const auto& e : s.extra) {
    const int gid = e.group == "ANALOG" ? 2 : e.group == "TRIAL" ? 3 : 1;
    param(gid, e.name, e.type, e.dims, e.numbers, e.text);
  }
  p.u8(0);  // the end of the chain
  p.u8(0);
  const size_t pblocks = (p.out.size() + 511) / 512;
  p.pad(pblocks * 512);
  p.out[2] = static_cast<char>(pblocks);
  const int data_block = 2 + static_cast<int>(pblocks);

  // Header.
  C3dBytes h(s.processor);
  h.u8(2);
  h.u8(0x50);
  h.i16(points);
  h.i16(analog);
  h.i16(s.first_frame);
  h.i16(s.first_frame + nframes - 1);
  h.i16(10);  // max interpolation gap
  h.f32(scale);
  h.i16(data_block);
  h.i16(s.analog_ratio);
  h.f32(s.rate);
  h.pad(512);

  // Data: points then analog samples (a recognisable filler the reader must skip).
  C3dBytes d(s.processor);
  for (const auto& frame : s.frames) {
    for (const C3dPointSample& q : frame) {
      if (s.floats) {
        d.f32(q.x);
        d.f32(q.y);
        d.f32(q.z);
        d.f32(q.residual);
      } else {
        d.i16(static_cast<int>(std::lround(q.x / s.scale)));
        d.i16(static_cast<int>(std::lround(q.y / s.scale)));
        d.i16(static_cast<int>(std::lround(q.z / s.scale)));
        d.i16(q.residual < 0 ? -1 : static_cast<int>(std::lround(q.residual)));
      }
    }
    for (int a = 0; a < analog; ++a) {
      if (s.floats)
        d.f32(-12345.0);
      else
        d.i16(-32768);
    }
  }
  return h.out + p.out + d.out;
}

}  // namespace mrac::test
