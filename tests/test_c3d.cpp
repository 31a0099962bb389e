// C3D reader: synthetic files in every storage format (written by tests/c3d_writer.hpp) read back,
// gaps and residuals, analog data skipped, every malformed case with its message, and the CMU
// corpus trial (skipped without the corpus).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "c3d_writer.hpp"
#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/bvh_writer.hpp"
#include "mrac/formats/c3d_reader.hpp"
#include "mrac/formats/marker_skeleton.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "test_util.hpp"

namespace mrac {
namespace {

using formats::C3dMarkers;
using formats::C3dPoint;
using formats::C3dProcessor;
using formats::C3dReadOptions;
using formats::readC3dBytes;
using formats::readC3dFile;
using test::C3dPointSample;
using test::C3dWriteSpec;
using test::writeC3d;

constexpr int kFrames = 30, kMarkers = 3;

/// A known marker position (mm): smooth, different per marker and axis, within ±2000 mm. As floats
/// (exact in float storage).
C3dPointSample knownPoint(int f, int m) {
  C3dPointSample p;
  p.x = static_cast<float>(1000.0 * std::sin(0.1 * f + m) + 100.0 * m);
  p.y = static_cast<float>(-800.0 * std::cos(0.07 * f + 2 * m));
  p.z = static_cast<float>(900.0 + 50.0 * m + 10.0 * f);
  p.residual = 1.5 + m;
  return p;
}

C3dWriteSpec knownSpec(int processor, bool floats) {
  C3dWriteSpec s;
  s.processor = processor;
  s.floats = floats;
  s.scale = 0.1;
  s.rate = 100.0;
  s.labels = {"LASI", "RASI", "LPSI"};
  s.frames.assign(kFrames, std::vector<C3dPointSample>(kMarkers));
  for (int f = 0; f < kFrames; ++f)
    for (int m = 0; m < kMarkers; ++m) s.frames[f][m] = knownPoint(f, m);
  return s;
}

struct Storage {
  int processor;
  bool floats;
  C3dProcessor expect;
};

class C3dStorage : public ::testing::TestWithParam<Storage> {};

TEST_P(C3dStorage, KnownMarkersReadBack) {
  const Storage st = GetParam();
  const C3dMarkers c = readC3dBytes(writeC3d(knownSpec(st.processor, st.floats)), "known.c3d");
  EXPECT_EQ(c.processor, st.expect);
  EXPECT_EQ(c.float_storage, st.floats);
  EXPECT_EQ(c.num_markers, kMarkers);
  EXPECT_EQ(c.num_frames, kFrames);
  EXPECT_EQ(c.first_frame, 1);
  EXPECT_EQ(c.last_frame, kFrames);
  EXPECT_EQ(c.rate, 100.0);  // exact in every float format
  EXPECT_EQ(c.units, "mm");
  EXPECT_EQ(c.metres_per_unit, 0.001);
  EXPECT_EQ(c.scale, (st.floats ? -1.0 : 1.0) * static_cast<double>(0.1f));
  EXPECT_EQ(c.labels, (std::vector<std::string>{"LASI", "RASI", "LPSI"}));
  EXPECT_EQ(c.interpolatedCount(), 0);
  const double scale = static_cast<double>(0.1f);
  for (int f = 0; f < kFrames; ++f)
    for (int m = 0; m < kMarkers; ++m) {
      ASSERT_EQ(c.pointState(f, m), C3dPoint::Measured);
      const C3dPointSample p = knownPoint(f, m);
      const Vec3 want(p.x, p.y, p.z);
      if (st.floats) {
        // Floats are exact: the reader multiplies by the same metres per unit.
        EXPECT_EQ(c.position(f, m), Vec3(want * 0.001)) << f << " " << m;
      } else {
        // int16 × scale: the writer rounds to the nearest multiple of 0.1 mm, the reader multiplies
        // back by the float scale; within half a step (and the float scale's relative error).
        const Vec3 ints = (want / 0.1).array().round().matrix();
        EXPECT_EQ(c.position(f, m), Vec3(ints * (scale * 0.001))) << f << " " << m;
        EXPECT_LE((c.position(f, m) - want * 0.001).cwiseAbs().maxCoeff(), 0.5 * scale * 0.001 + 1e-9);
      }
    }
}

INSTANTIATE_TEST_SUITE_P(Formats, C3dStorage,
                         ::testing::Values(Storage{84, false, C3dProcessor::Intel},
                                           Storage{84, true, C3dProcessor::Intel},
                                           Storage{85, false, C3dProcessor::Dec}, Storage{85, true, C3dProcessor::Dec},
                                           Storage{86, true, C3dProcessor::Mips},
                                           Storage{86, false, C3dProcessor::Mips}),
                         [](const ::testing::TestParamInfo<Storage>& i) {
                           return std::string(i.param.processor == 84   ? "Intel"
                                              : i.param.processor == 85 ? "Dec"
                                                                        : "Mips") +
                                  (i.param.floats ? "Float" : "Int16");
                         });

TEST(C3d, DecFloatIsTheVaxFormat) {
  // Hand-made bytes: 120.0 as a VAX F-float is 0x43f0 0x0000 stored as f0 43 00 00 (the CMU file's
  // rate); 0.5 is f = 0, e = 128: 0x4000 → 00 40 00 00; -2.0 is 0xc100 → 00 c1 00 00.
  C3dWriteSpec s = knownSpec(85, true);
  s.rate = 120.0;
  std::string bytes = writeC3d(s);
  EXPECT_EQ(bytes.substr(20, 4), std::string("\xf0\x43\x00\x00", 4));
  EXPECT_EQ(readC3dBytes(bytes, "dec.c3d").rate, 120.0);
  test::C3dBytes w(85);
  w.f32(0.5);
  w.f32(-2.0);
  EXPECT_EQ(w.out, std::string("\x00\x40\x00\x00\x00\xc1\x00\x00", 8));
}

TEST(C3d, ResidualsMakeGapsAndShortGapsAreInterpolated) {
  for (const bool floats : {false, true}) {
    SCOPED_TRACE(floats ? "float" : "int16");
    C3dWriteSpec s = knownSpec(84, floats);
    // 100 Hz, max gap 0.1 s = 10 frames. Marker 0: frames 0-1 missing (an end: stays missing);
    // marker 1: frames 5-7 (3: interpolated) and 20-29 (an end); marker 2: 10-25 (16: too long).
    auto drop = [&](int m, int a, int b) {
      for (int f = a; f <= b; ++f) s.frames[f][m].residual = -1;
    };
    drop(0, 0, 1);
    drop(1, 5, 7);
    drop(1, 20, 29);
    drop(2, 10, 25);
    const C3dMarkers c = readC3dBytes(writeC3d(s), "gaps.c3d");
    EXPECT_EQ(c.max_gap_frames, 10);
    EXPECT_EQ(c.interpolated, (std::vector<int>{0, 3, 0}));
    EXPECT_EQ(c.missing, (std::vector<int>{2, 10, 16}));
    EXPECT_EQ(c.interpolatedCount(), 3);
    EXPECT_FALSE(c.valid(0, 0));
    EXPECT_FALSE(c.valid(1, 0));
    EXPECT_TRUE(c.valid(2, 0));
    EXPECT_EQ(c.position(0, 0), Vec3::Zero());  // missing positions are zero, flagged
    for (int f = 5; f <= 7; ++f) {
      EXPECT_EQ(c.pointState(f, 1), C3dPoint::Interpolated);
      const double t = (f - 4) / 4.0;
      const Vec3 want = c.position(4, 1) + t * (c.position(8, 1) - c.position(4, 1));
      EXPECT_LE((c.position(f, 1) - want).norm(), 1e-15);
    }
    for (int f = 10; f <= 25; ++f) EXPECT_EQ(c.pointState(f, 2), C3dPoint::Missing);
    // A longer allowed gap fills marker 2 too; none fills nothing.
    C3dReadOptions o;
    o.max_gap_seconds = 0.2;
    EXPECT_EQ(readC3dBytes(writeC3d(s), "gaps.c3d", o).interpolated, (std::vector<int>{0, 3, 16}));
    o.max_gap_seconds = 0;
    EXPECT_EQ(readC3dBytes(writeC3d(s), "gaps.c3d", o).interpolatedCount(), 0);
  }
}

TEST(C3d, NonFiniteFloatCoordinatesAreGaps) {
  C3dWriteSpec s = knownSpec(84, true);
  s.frames[3][0].x = std::nan("");
  s.frames[4][0].y = HUGE_VAL;
  const C3dMarkers c = readC3dBytes(writeC3d(s), "nan.c3d");
  EXPECT_EQ(c.pointState(3, 0), C3dPoint::Interpolated);
  EXPECT_EQ(c.pointState(4, 0), C3dPoint::Interpolated);
  EXPECT_TRUE(c.position(3, 0).allFinite());
}

TEST(C3d, AnalogDataIsSkipped) {
  for (const int proc : {84, 85, 86})
    for (const bool floats : {false, true}) {
      SCOPED_TRACE(std::to_string(proc) + (floats ? " float" : " int16"));
      C3dWriteSpec s = knownSpec(proc, floats);
      s.analog_channels = 3;
      s.analog_ratio = 4;
      const C3dMarkers with = readC3dBytes(writeC3d(s), "analog.c3d");
      const C3dMarkers without = readC3dBytes(writeC3d(knownSpec(proc, floats)), "plain.c3d");
      EXPECT_EQ(with.analog_channels, 3);
      EXPECT_EQ(with.analog_ratio, 4);
      EXPECT_EQ(with.positions, without.positions);
      EXPECT_EQ(with.num_frames, kFrames);
    }
}

TEST(C3d, LabelsFromLabels2AndDefaults) {
  C3dWriteSpec s = knownSpec(84, false);
  s.labels_split = 2;
  EXPECT_EQ(readC3dBytes(writeC3d(s), "l2.c3d").labels, (std::vector<std::string>{"LASI", "RASI", "LPSI"}));
  s.labels = {"A"};
  s.labels_split = -1;
  EXPECT_EQ(readC3dBytes(writeC3d(s), "few.c3d").labels, (std::vector<std::string>{"A", "POINT2", "POINT3"}));
}

TEST(C3d, UnitsAndFirstFrame) {
  C3dWriteSpec s = knownSpec(86, true);
  s.units = "cm";
  s.first_frame = 187;
  const C3dMarkers c = readC3dBytes(writeC3d(s), "cm.c3d");
  EXPECT_EQ(c.metres_per_unit, 0.01);
  EXPECT_EQ(c.first_frame, 187);
  EXPECT_EQ(c.last_frame, 187 + kFrames - 1);
  EXPECT_EQ(c.position(0, 0).z(), static_cast<double>(knownPoint(0, 0).z) * 0.01);
  s.units = "m";
  EXPECT_EQ(readC3dBytes(writeC3d(s), "m.c3d").metres_per_unit, 1.0);
  C3dReadOptions o;
  o.metres_per_unit = 0.5;
  s.units = "furlong";  // the option overrides an unknown unit
  EXPECT_EQ(readC3dBytes(writeC3d(s), "f.c3d", o).metres_per_unit, 0.5);
}

TEST(C3d, ParametersAreDecoded) {
  C3dWriteSpec s = knownSpec(86, false);
  s.extra.push_back({"TRIAL", "CAMERA_RATE", 4, {}, {120.0}, ""});
  s.extra.push_back({"POINT", "X_SCREEN", -1, {2}, {}, "+X"});
  s.extra.push_back({"POINT", "LIMITS", 2, {2, 2}, {-3, 4, 300, -32768}, ""});
  s.extra.push_back({"POINT", "FLAGS", 1, {3}, {0, 7, 255}, ""});
  const C3dMarkers c = readC3dBytes(writeC3d(s), "params.c3d");
  ASSERT_NE(c.parameter("trial", "camera_rate"), nullptr);
  EXPECT_EQ(c.parameter("TRIAL", "CAMERA_RATE")->numbers, std::vector<double>{120.0});
  EXPECT_EQ(c.parameter("POINT", "X_SCREEN")->strings, std::vector<std::string>{"+X"});
  EXPECT_EQ(c.parameter("POINT", "LIMITS")->numbers, (std::vector<double>{-3, 4, 300, -32768}));
  EXPECT_EQ(c.parameter("POINT", "LIMITS")->dims, (std::vector<int>{2, 2}));
  EXPECT_EQ(c.parameter("POINT", "FLAGS")->numbers, (std::vector<double>{0, 7, 255}));
  EXPECT_EQ(c.parameter("POINT", "NOPE"), nullptr);
}

// ---- malformed files ----

/// The byte offset of the parameter item `name` of group `gid` (its name-length byte).
size_t itemAt(const std::string& bytes, int gid, const std::string& name) {
  const std::string key = std::string(1, static_cast<char>(name.size())) + static_cast<char>(gid) + name;
  const size_t at = bytes.find(key, 512);
  if (at == std::string::npos) ADD_FAILURE() << "no parameter " << name;
  return at;
}

void put16le(std::string& b, size_t at, int v) {
  b[at] = static_cast<char>(v & 0xff);
  b[at + 1] = static_cast<char>((v >> 8) & 0xff);
}

struct Bad {
  const char* name;
  std::string bytes;
  long long offset;  // the byte the message names
  const char* says;
};

std::vector<Bad> badFiles() {
  const std::string good = writeC3d(knownSpec(84, false));  // Intel int16, parameters at 512
  std::vector<Bad> v;
  auto mutate = [&](const char* name, auto&& f, long long offset, const char* says) {
    std::string b = good;
    f(b);
    v.push_back({name, b, offset, says});
  };
  v.push_back({"empty", "", 0, "expected a 512-byte C3D header"});
  v.push_back({"truncated header", good.substr(0, 300), 0, "the file ends (300 bytes)"});
  mutate(
      "no key", [](std::string& b) { b[1] = 0x51; }, 1, "expected 0x50");
  mutate(
      "parameter block 0", [](std::string& b) { b[0] = 0; }, 0, "2 or more");
  mutate(
      "parameter pointer past the end", [](std::string& b) { b[0] = static_cast<char>(200); }, 0,
      "past the end of the file");
  mutate(
      "unknown processor", [](std::string& b) { b[515] = 99; }, 515, "processor type 84 (Intel)");
  const size_t scale = itemAt(good, 1, "SCALE");
  const size_t scale_link = scale + 2 + 5;
  mutate(
      "a chain pointing backwards", [&](std::string& b) { put16le(b, scale_link, -20); },
      static_cast<long long>(scale_link), "points backwards");
  mutate(
      "a chain pointing at itself (a loop)", [&](std::string& b) { put16le(b, scale_link, -7); },
      static_cast<long long>(scale_link), "points backwards");
  mutate(
      "a chain pointing into its own data", [&](std::string& b) { put16le(b, scale_link, 3); },
      static_cast<long long>(scale_link), "points backwards");
  mutate(
      "a chain pointing past the end", [&](std::string& b) { put16le(b, scale_link, 30000); },
      static_cast<long long>(scale_link), "points past the end of the file");
  mutate(
      "bad parameter type", [&](std::string& b) { b[scale_link + 2] = 3; }, static_cast<long long>(scale_link + 2),
      "expected the type -1 (char)");
  mutate(
      "too many dimensions", [&](std::string& b) { b[scale_link + 3] = 9; }, static_cast<long long>(scale_link + 3),
      "expected 0 to 7 dimensions, got 9");
  mutate(
      "absurd dimensions",
      [&](std::string& b) {
        b[scale_link + 3] = 4;
        for (int k = 0; k < 4; ++k) b[scale_link + 4 + k] = static_cast<char>(255);
      },
      static_cast<long long>(scale_link + 8), "4228250625 float values (dimensions [255 255 255 255]) run past");
  mutate(
      "group id 0", [&](std::string& b) { b[scale + 1] = 0; }, static_cast<long long>(scale + 1), "non-zero group id");
  mutate(
      "non-finite scale",
      [&](std::string& b) {
        const size_t data = scale_link + 4;
        b[data] = 0, b[data + 1] = 0, b[data + 2] = static_cast<char>(0xc0), b[data + 3] = 0x7f;  // NaN
      },
      static_cast<long long>(scale), "expected a finite, non-zero POINT:SCALE");
  mutate(
      "zero scale", [&](std::string& b) { b.replace(scale_link + 4, 4, std::string(4, '\0')); },
      static_cast<long long>(scale), "non-zero POINT:SCALE");
  const size_t rate = itemAt(good, 1, "RATE");
  mutate(
      "zero rate", [&](std::string& b) { b.replace(rate + 2 + 4 + 2 + 2, 4, std::string(4, '\0')); },
      static_cast<long long>(rate), "expected a positive frame rate");
  mutate(
      "absurd point count", [](std::string& b) { put16le(b, 2, 60000); },
      static_cast<long long>(itemAt(good, 1, "USED")), "POINT:USED is 3, the header (byte 2) says 60000");
  mutate(
      "no points",
      [&](std::string& b) {
        put16le(b, 2, 0);
        put16le(b, itemAt(good, 1, "USED") + 2 + 4 + 2 + 2, 0);
      },
      2, "expected at least one 3-D point");
  mutate(
      "absurd frame count", [](std::string& b) { put16le(b, 8, 65000); }, 1024, "the file is truncated: 65000 frames");
  mutate(
      "last frame before the first", [](std::string& b) { put16le(b, 6, 40); }, 6, "expected first <= last");
  mutate(
      "data start past the end", [](std::string& b) { put16le(b, 16, 5000); }, 16,
      "the data section starts at block 5000");
  mutate(
      "data start in the header", [](std::string& b) { put16le(b, 16, 1); }, 16, "2 or more");
  v.push_back({"truncated data", good.substr(0, good.size() - 5), 1024, "the file is truncated: 30 frames"});
  mutate(
      "analog counts disagree", [](std::string& b) { put16le(b, 4, 6); }, 4, "6 analog samples per frame");
  mutate(
      "unknown units",
      [&](std::string& b) {
        const size_t u = itemAt(good, 1, "UNITS");
        b[u + 2 + 5 + 2 + 4] = 'q';
      },
      static_cast<long long>(itemAt(good, 1, "UNITS")), "POINT:UNITS is \"mq\"");
  {
    // A parameter whose data run past the largest parameter section (255 blocks), in a large file.
    std::string b = good;
    b[scale_link + 3] = 2;
    b[scale_link + 4] = static_cast<char>(255);
    b[scale_link + 5] = static_cast<char>(255);
    b.resize(600000, '\0');
    v.push_back({"parameters past 255 blocks", b, static_cast<long long>(scale_link + 6),
                 "run past the end of the parameter section (255 blocks"});
  }
  return v;
}

TEST(C3dErrors, EachMalformedFileNamesFileOffsetAndExpectation) {
  for (const Bad& b : badFiles()) {
    SCOPED_TRACE(b.name);
    try {
      readC3dBytes(b.bytes, "bad.c3d");
      ADD_FAILURE() << "no error for: " << b.name;
    } catch (const MocapError& e) {
      const std::string where = "bad.c3d: byte " + std::to_string(b.offset) + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos) << e.what();
    }
  }
}

TEST(C3dErrors, EveryTruncationIsAnError) {
  // Every prefix of a valid file (with analog data) is refused with a MocapError, never a crash.
  C3dWriteSpec s = knownSpec(85, true);
  s.analog_channels = 1;
  s.analog_ratio = 2;
  const std::string good = writeC3d(s);
  for (size_t n = 0; n < good.size(); n += 7) EXPECT_THROW(readC3dBytes(good.substr(0, n), "cut.c3d"), MocapError) << n;
}

TEST(C3dErrors, FilesThatCannotBeRead) {
  try {
    readC3dFile("/nonexistent/clip.c3d");
    ADD_FAILURE();
  } catch (const MocapError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/clip.c3d: cannot open"), std::string::npos) << e.what();
  }
  const std::string dir = ::testing::TempDir();
  EXPECT_THROW(readC3dFile(dir), MocapError);
  const std::string big = dir + "/big.c3d";
  { std::ofstream(big, std::ios::binary) << writeC3d(knownSpec(84, false)); }
  C3dReadOptions o;
  o.max_file_bytes = 1000;
  try {
    readC3dFile(big, o);
    ADD_FAILURE();
  } catch (const MocapError& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 1000"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readC3dFile(big).num_frames, kFrames);
  std::filesystem::remove(big);
}

// ---- the CMU corpus trial ----

TEST(C3dCorpus, CmuBasketballTrial) {
  MRAC_REQUIRE_CORPUS(corpus);
  const std::string path = corpus + "/mocap/cmu-c3d/cmu_dribble_shoot_basketball.c3d";
  const auto t0 = std::chrono::steady_clock::now();
  const C3dMarkers c = readC3dFile(path);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("read %s: %d markers, %d frames at %g Hz in %.2f ms\n", path.c_str(), c.num_markers, c.num_frames, c.rate,
              ms);
  EXPECT_EQ(c.processor, C3dProcessor::Dec);
  EXPECT_FALSE(c.float_storage);
  EXPECT_NEAR(c.scale, 0.0980213, 1e-6);
  EXPECT_EQ(c.num_markers, 41);
  EXPECT_EQ(c.num_frames, 494);  // the corpus README: 494 @ 120
  EXPECT_EQ(c.first_frame, 187);
  EXPECT_EQ(c.last_frame, 680);
  EXPECT_EQ(c.rate, 120.0);
  EXPECT_EQ(c.units, "mm");
  ASSERT_EQ(c.labels.size(), 41u);
  EXPECT_EQ(c.labels.front(), "Justin:LFHD");
  EXPECT_EQ(c.labels.back(), "Justin:RMT5");
  EXPECT_GE(c.markerIndex("Justin:LKNE"), 0);
  EXPECT_EQ(c.parameter("POINT", "Y_SCREEN")->strings[0], "+Z");  // Z up
  for (int f = 0; f < c.num_frames; ++f)
    for (int m = 0; m < c.num_markers; ++m)
      if (c.valid(f, m)) {
        const Vec3& p = c.position(f, m);
        ASSERT_LT(p.head<2>().norm(), 4.0) << c.labels[m] << " frame " << f;  // inside the capture volume
        ASSERT_GT(p.z(), -0.05) << c.labels[m] << " frame " << f;
        ASSERT_LT(p.z(), 3.5) << c.labels[m] << " frame " << f;  // the ball is shot: hands go high
      }
  // The pelvis markers (CMU names: front / back waist) at about hip height in the first frame
  // (the actor stands dribbling).
  for (const char* l : {"Justin:LFWT", "Justin:RFWT", "Justin:LBWT", "Justin:RBWT"}) {
    const int m = c.markerIndex(l);
    ASSERT_GE(m, 0) << l;
    ASSERT_TRUE(c.valid(0, m)) << l;
    EXPECT_GT(c.position(0, m).z(), 0.8) << l;
    EXPECT_LT(c.position(0, m).z(), 1.25) << l;
  }
  // Head above the pelvis, toes near the floor.
  EXPECT_GT(c.position(0, c.markerIndex("Justin:LFHD")).z(), 1.5);
  EXPECT_LT(c.position(0, c.markerIndex("Justin:LTOE")).z(), 0.2);
}

}  // namespace
}  // namespace mrac

namespace mrac {
namespace {

// ---- joint centres from markers (marker_skeleton.hpp) and retargeting ----

TEST(C3dSkeleton, MissingMarkersAreNamed) {
  const C3dMarkers c = readC3dBytes(writeC3d(knownSpec(84, false)), "three.c3d");
  try {
    formats::markerSkeleton(c);
    ADD_FAILURE();
  } catch (const MocapError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.rfind("three.c3d: no marker for RPSI (or RBWT), LKNE, RKNE", 0), 0u) << w;
    EXPECT_NE(w.find("labels in the file: LASI RASI LPSI"), std::string::npos) << w;
  }
}

TEST(C3dCorpus, CmuBasketballJointCentresRetarget) {
  MRAC_REQUIRE_CORPUS(corpus);
  const C3dMarkers c = readC3dFile(corpus + "/mocap/cmu-c3d/cmu_dribble_shoot_basketball.c3d");
  formats::MarkerSkeletonInfo info;
  const SkeletonMotion m = formats::markerSkeleton(c, {}, &info);
  validateSkeletonMotion(m);
  EXPECT_EQ(info.held_frames, 0);
  EXPECT_EQ(m.num_frames, 494);
  EXPECT_EQ(m.units.up, UpAxis::Z);
  bool pelvis_alias = false;
  for (const auto& [role, label] : info.used) pelvis_alias |= role == "LASI" && label == "Justin:LFWT";
  EXPECT_TRUE(pelvis_alias);
  std::vector<Pose> X;
  auto at = [&](const char* j) { return X[static_cast<size_t>(m.jointIndex(j))].p; };
  for (int f = 0; f < m.num_frames; f += 50) {
    SCOPED_TRACE(f);
    skeletonForwardKinematics(m, f, X);
    for (const char* side : {"r_", "l_"}) {
      const std::string s = side;
      const double thigh = (at((s + "hip").c_str()) - at((s + "knee").c_str())).norm();
      const double shank = (at((s + "knee").c_str()) - at((s + "ankle").c_str())).norm();
      const double upper = (at((s + "shoulder").c_str()) - at((s + "elbow").c_str())).norm();
      const double fore = (at((s + "elbow").c_str()) - at((s + "hand").c_str())).norm();
      EXPECT_GT(thigh, 0.33);
      EXPECT_LT(thigh, 0.55);
      EXPECT_GT(shank, 0.33);
      EXPECT_LT(shank, 0.52);
      EXPECT_GT(upper, 0.22);
      EXPECT_LT(upper, 0.40);
      EXPECT_GT(fore, 0.20);
      EXPECT_LT(fore, 0.35);
    }
    const double hips = (at("r_hip") - at("l_hip")).norm();
    EXPECT_GT(hips, 0.12);
    EXPECT_LT(hips, 0.25);
    EXPECT_GT(at("head").z(), at("chest").z());
    EXPECT_GT(at("chest").z(), at("pelvis").z());
  }
  skeletonForwardKinematics(m, 0, X);
  EXPECT_GT(at("pelvis").z(), 0.75);
  EXPECT_LT(at("pelvis").z(), 1.15);

  // Retargeting takes it (naming "c3d-markers"); the actor travels, so auto picks upper-body.
  const Robot robot = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  RetargetOptions ro;
  ro.tasks = TaskMode::Auto;
  const RetargetModel model = makeRetargetModel(m, robot, ro);
  EXPECT_EQ(model.naming, "c3d-markers");
  const LandmarkMotion lm = retarget(m, robot, ro);
  EXPECT_EQ(static_cast<int>(lm.frames.size()), m.num_frames - model.first_frame);
  EXPECT_EQ(lm.tasks, TaskMode::UpperBody) << lm.tasks_reason;
  std::printf("c3d retarget: leg scale %.3f, first frame %d, %s (%s)\n", model.leg_scale, model.first_frame,
              taskModeName(lm.tasks), lm.tasks_reason.c_str());
  for (const LandmarkFrame& fr : lm.frames)
    for (int l = 0; l < kLandmarkCount; ++l) ASSERT_TRUE(fr.p[static_cast<size_t>(l)].allFinite());
}

}  // namespace
}  // namespace mrac

// ---- one known motion written as C3D markers and as BVH: the same landmarks (docs/mocap.md) ----

namespace mrac {
namespace {

// Tolerances of the pair (docs/mocap.md "C3D and BVH of one motion"): the C3D holds float32
// millimetres (a relative rounding of 6e-8, 0.1 µm at 1.5 m), which the joint-centre rules carry
// through marker baselines of 10 cm; the BVH's numbers read back exactly.
constexpr double kPairPosition = 1e-6;  // m (measured 1.7e-7)
constexpr double kPairAngle = 1e-5;  // rad (measured 1.2e-6)

// A standing skeleton named like LAFAN1, Z up, metres, facing +x, arms hanging with bent elbows; per
// frame a sway, a yaw, hip and knee flexion, an arm swing, a chest twist and a head nod.
SkeletonMotion knownPairMotion() {
  SkeletonMotion m;
  m.source = "pair";
  m.rate = 100.0;
  m.units.up = UpAxis::Z;
  auto add = [&](const char* name, int parent, Vec3 offset) {
    SkeletonJoint j;
    j.name = name;
    j.parent = parent;
    j.offset = offset;
    m.joints.push_back(j);
    return m.jointCount() - 1;
  };
  const int hips = add("Hips", -1, Vec3(0, 0, 0.95));
  m.joints[0].track = 0;
  m.num_tracks = 1;
  int leg[2][4], arm[2][3];
  for (int s = 0; s < 2; ++s) {
    const double y = s == 0 ? -1 : 1;  // right, left
    const std::string side = s == 0 ? "Right" : "Left";
    leg[s][0] = add((side + "UpLeg").c_str(), hips, Vec3(0, 0.09 * y, 0));
    leg[s][1] = add((side + "Leg").c_str(), leg[s][0], Vec3(0.0, 0.0, -0.42));
    leg[s][2] = add((side + "Foot").c_str(), leg[s][1], Vec3(0.0, 0.0, -0.40));
    leg[s][3] = add((side + "Toe").c_str(), leg[s][2], Vec3(0.14, 0.0, -0.07));
  }
  const int chest = add("Spine2", hips, Vec3(0, 0, 0.30));
  add("Head", chest, Vec3(0.02, 0, 0.30));
  for (int s = 0; s < 2; ++s) {
    const double y = s == 0 ? -1 : 1;
    const std::string side = s == 0 ? "Right" : "Left";
    arm[s][0] = add((side + "Arm").c_str(), chest, Vec3(0, 0.18 * y, 0.20));
    arm[s][1] = add((side + "ForeArm").c_str(), arm[s][0], Vec3(0, 0, -0.28));
    arm[s][2] = add((side + "Hand").c_str(), arm[s][1], Vec3(0, 0, -0.25));
  }
  const int frames = 100;
  for (int f = 0; f < frames; ++f) {
    m.addFrame();
    const double t = f / m.rate, w = 2 * M_PI * 0.8 * t, s = std::sin(w);
    auto rot = [](double rx, double ry, double rz) {
      return Eigen::Quaterniond(Eigen::AngleAxisd(rz, Vec3::UnitZ()) * Eigen::AngleAxisd(ry, Vec3::UnitY()) *
                                Eigen::AngleAxisd(rx, Vec3::UnitX()));
    };
    m.translations[static_cast<size_t>(f)] = Vec3(0.03 * s, 0.02 * std::cos(w), 0.95 - 0.02 * (1 - std::cos(w)));
    m.rotation(f, hips) = rot(0.03 * s, 0.05, 0.2 * s);
    for (int k = 0; k < 2; ++k) {
      const double sign = k == 0 ? 1 : -1;
      m.rotation(f, leg[k][0]) = rot(0.02 * sign, -0.3 - 0.2 * sign * s, 0.05 * sign);
      m.rotation(f, leg[k][1]) = rot(0, 0.4 + 0.2 * sign * s, 0);
      m.rotation(f, leg[k][2]) = rot(0.05, -0.1, 0.1 * sign);
      m.rotation(f, arm[k][0]) = rot(0.15 * sign, -0.4 * sign * s, 0.1);
      m.rotation(f, arm[k][1]) = rot(0, -0.5 - 0.3 * s, 0);
      m.rotation(f, arm[k][2]) = rot(0.2 * s, 0.1, -0.1);
    }
    m.rotation(f, chest) = rot(0.05 * s, 0.1, 0.25 * s);
    m.rotation(f, m.jointIndex("Head")) = rot(0, 0.2 * s, 0.1);
  }
  validateSkeletonMotion(m);
  return m;
}

// Plug-in-gait markers (mm) of the motion, placed so that the joint-centre rules of
// marker_skeleton.cpp give back the motion's joints and segment frames: the pelvis markers by
// Bell's regression run backwards (hip centres ±0.36 W across, W = 0.25 m), the thorax, head and
// wrist markers symmetric about their joints in the joint's frame, and the lateral knee, ankle and
// elbow markers, whose medial directions depend on the markers themselves, by fixed-point iteration
// of "joint = marker + offset × direction(marker)" (a contraction: 100 rounds reach rounding).
C3dWriteSpec pairMarkers(const SkeletonMotion& m) {
  const std::vector<std::string> labels = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK",
                                           "LHEE", "RHEE", "LTOE", "RTOE", "LSHO", "RSHO", "LELB", "RELB",
                                           "LWRA", "LWRB", "RWRA", "RWRB", "LFIN", "RFIN", "LFHD", "RFHD",
                                           "LBHD", "RBHD", "C7",   "T10",  "CLAV", "STRN"};
  C3dWriteSpec s;
  s.processor = 84;
  s.floats = true;
  s.scale = 0.1;
  s.rate = m.rate;
  s.labels = labels;
  const formats::MarkerSkeletonOptions o;
  const double r = o.marker_diameter / 2;
  std::vector<Pose> X;
  auto P = [&](const char* j) -> const Pose& { return X[static_cast<size_t>(m.jointIndex(j))]; };
  for (int f = 0; f < m.num_frames; ++f) {
    skeletonForwardKinematics(m, f, X);
    std::map<std::string, Vec3> k;
    const Mat3 Rp = P("Hips").R;
    const Vec3 pelvis = P("Hips").p, left = Rp.col(1);
    const double W = 0.09 / 0.36;
    const Vec3 O = pelvis + Rp * Vec3(0.19 * W, 0, 0.30 * W);
    k["LASI"] = O + Rp * Vec3(0, W / 2, 0);
    k["RASI"] = O - Rp * Vec3(0, W / 2, 0);
    k["LPSI"] = O + Rp * Vec3(-0.15, 0.05, 0);
    k["RPSI"] = O + Rp * Vec3(-0.15, -0.05, 0);
    for (int side = 0; side < 2; ++side) {
      const std::string S = side == 0 ? "R" : "L", name = side == 0 ? "Right" : "Left";
      const Vec3 medial = (side == 0 ? 1.0 : -1.0) * left;
      const Vec3 hip = P((name + "UpLeg").c_str()).p, knee = P((name + "Leg").c_str()).p;
      const Vec3 ankle = P((name + "Foot").c_str()).p, toe = P((name + "Toe").c_str()).p;
      const Mat3 Rf = P((name + "Foot").c_str()).R;
      k[S + "TOE"] = toe;
      k[S + "HEE"] = ankle + Rf * Vec3(-0.06, 0, -0.06);
      Vec3 M = knee - (o.knee_width / 2 + r) * medial;  // knee: M + d · across(medial, M − hip) = knee
      for (int it = 0; it < 100; ++it) {
        const Vec3 thigh = (M - hip).normalized(), a = (medial - medial.dot(thigh) * thigh).normalized();
        M = knee - (o.knee_width / 2 + r) * a;
      }
      k[S + "KNE"] = M;
      Vec3 A = ankle - (o.ankle_width / 2 + r) * medial;  // ankle: along unit(shank × (toe − heel)), medial
      for (int it = 0; it < 100; ++it) {
        Vec3 ma = (A - knee).normalized().cross(k[S + "TOE"] - k[S + "HEE"]).normalized();
        if (ma.dot(medial) < 0) ma = -ma;
        A = ankle - (o.ankle_width / 2 + r) * ma;
      }
      k[S + "ANK"] = A;
      const Vec3 shoulder = P((name + "Arm").c_str()).p, elbow = P((name + "ForeArm").c_str()).p;
      const Pose& hand = P((name + "Hand").c_str());
      k[S + "SHO"] = shoulder + o.shoulder_offset * P("Spine2").R.col(2);
      k[S + "WRA"] = hand.p + hand.R * Vec3(0, 0.03, 0);
      k[S + "WRB"] = hand.p - hand.R * Vec3(0, 0.03, 0);
      k[S + "FIN"] = hand.p + hand.R * Vec3(0.08, 0, 0);
      const Vec3 line = (hand.p - shoulder).normalized();
      const Vec3 out = (elbow - shoulder) - (elbow - shoulder).dot(line) * line;  // from the line to the elbow
      Vec3 E = elbow + (o.elbow_width / 2 + r) * out.normalized();
      for (int it = 0; it < 100; ++it) {  // elbow: E + d · (towards the shoulder–wrist line) = elbow
        const Vec3 towards = (shoulder + (E - shoulder).dot(line) * line - E).normalized();
        E = elbow - (o.elbow_width / 2 + r) * towards;
      }
      k[S + "ELB"] = E;
    }
    const Pose& T = P("Spine2");
    k["C7"] = T.p + T.R * Vec3(-0.08, 0, 0.10);
    k["CLAV"] = T.p + T.R * Vec3(0.08, 0, 0.10);
    k["T10"] = T.p + T.R * Vec3(-0.08, 0, -0.10);
    k["STRN"] = T.p + T.R * Vec3(0.08, 0, -0.10);
    const Pose& H = P("Head");
    k["LFHD"] = H.p + H.R * Vec3(0.08, 0.07, 0);
    k["RFHD"] = H.p + H.R * Vec3(0.08, -0.07, 0);
    k["LBHD"] = H.p + H.R * Vec3(-0.08, 0.07, 0);
    k["RBHD"] = H.p + H.R * Vec3(-0.08, -0.07, 0);
    std::vector<C3dPointSample> row;
    for (const std::string& l : labels) {
      C3dPointSample p;
      p.x = 1000 * k.at(l).x();
      p.y = 1000 * k.at(l).y();
      p.z = 1000 * k.at(l).z();
      p.residual = 1;
      row.push_back(p);
    }
    s.frames.push_back(row);
  }
  return s;
}

TEST(C3dBvhPair, OneMotionGivesTheSameLandmarks) {
  const SkeletonMotion truth = knownPairMotion();
  const SkeletonMotion bvh = formats::readBvhString(formats::writeBvhString(truth), "pair.bvh");
  const SkeletonMotion c3d = formats::markerSkeleton(readC3dBytes(writeC3d(pairMarkers(truth)), "pair.c3d"));
  const Robot robot = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  RetargetOptions ro;
  ro.tasks = TaskMode::WholeBody;
  const RetargetModel mb = makeRetargetModel(bvh, robot, ro), mc = makeRetargetModel(c3d, robot, ro);
  EXPECT_EQ(mb.naming, "lafan1");
  EXPECT_EQ(mc.naming, "c3d-markers");
  EXPECT_EQ(mb.first_frame, mc.first_frame);
  EXPECT_NEAR(mb.leg_scale, mc.leg_scale, 1e-6);
  const LandmarkMotion lb = retarget(bvh, robot, ro), lc = retarget(c3d, robot, ro);
  ASSERT_EQ(lb.frames.size(), lc.frames.size());
  ASSERT_EQ(lb.frames.size(), 100u);
  double dp = 0, dr = 0;
  for (size_t f = 0; f < lb.frames.size(); ++f)
    for (int l = 0; l < kLandmarkCount; ++l) {
      dp = std::max(dp, (lb.frames[f].p[static_cast<size_t>(l)] - lc.frames[f].p[static_cast<size_t>(l)]).norm());
      const Landmark L = static_cast<Landmark>(l);
      if (L == Landmark::Pelvis || L == Landmark::Chest || L == Landmark::Head || L == Landmark::RHand ||
          L == Landmark::LHand)
        dr = std::max(dr, Eigen::AngleAxisd(lb.frames[f].R[static_cast<size_t>(l)].transpose() *
                                            lc.frames[f].R[static_cast<size_t>(l)])
                              .angle());
    }
  std::printf("C3D vs BVH of one motion: landmarks differ by at most %.3g m, orientations by %.3g rad\n", dp, dr);
  EXPECT_LT(dp, kPairPosition);
  EXPECT_LT(dr, kPairAngle);
  // The motion moves the landmarks (the agreement is not of two still clips): the right hand travels.
  double travel = 0;
  for (const LandmarkFrame& fr : lb.frames)
    travel = std::max(
        travel,
        (fr.p[static_cast<size_t>(Landmark::RHand)] - lb.frames[0].p[static_cast<size_t>(Landmark::RHand)]).norm());
  EXPECT_GT(travel, 0.05);
}

}  // namespace
}  // namespace mrac
