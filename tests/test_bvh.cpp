// BVH reader and writer: every corpus clip (skipped without the corpus), hand-written variants,
// round trips, and malformed inputs.
#include <cmath>
#include <sstream>

#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/bvh_writer.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "test_util.hpp"

namespace mrac {
namespace {

using formats::BvhReadOptions;
using formats::readBvhFile;
using formats::readBvhString;
using formats::writeBvhString;

// Reference positions are printed by tests/tools/bvh_fk_reference.py with 9 significant digits
// (≤ 5e-7 file units of rounding): compare in metres to 1e-8.
constexpr double kReferenceTol = 1e-8;
// Rotations after BVH → quaternion → Euler → text → quaternion (a few ulps per trigonometric step;
// measured ≤ 7e-15 rad and ≤ 8e-15 m on the corpus clips).
constexpr double kRoundTripRad = 1e-13;
constexpr double kRoundTripM = 1e-13;

constexpr double kCm = 0.01, kCmu = 0.0254 / 0.45;

std::vector<Channel> chans(std::initializer_list<Channel> c) { return c; }
const auto kDazRoot = chans({Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation,
                             Channel::Yrotation, Channel::Xrotation});
const auto kZxy = chans({Channel::Zrotation, Channel::Xrotation, Channel::Yrotation});
const auto kZyx = chans({Channel::Zrotation, Channel::Yrotation, Channel::Xrotation});
const auto kBandai = chans({Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation,
                            Channel::Xrotation, Channel::Yrotation});

struct Clip {
  const char* file;
  int frames;
  double rate;
  int joints, end_sites, channels;
  const char* root;
  std::vector<Channel> root_channels, joint_channels;  // joint_channels: every non-root joint
  const char* unit;
  double metres_per_unit;
};

// Frame counts and rates from the corpus README ("frames @ fps"); joint and channel counts from the
// hierarchies (tests/tools/bvh_fk_reference.py parses the same files independently).
const std::vector<Clip>& clips() {
  static const std::vector<Clip> c = {
      {"mocap/cmu-bvh/13_10.bvh", 2397, 120, 57, 14, 132, "hip", kDazRoot, kZxy, "cm", kCm},
      {"mocap/cmu-bvh/14_07.bvh", 2219, 120, 57, 14, 132, "hip", kDazRoot, kZxy, "cm", kCm},
      {"mocap/cmu-bvh/02_01.bvh", 344, 120, 57, 14, 132, "hip", kDazRoot, kZxy, "cm", kCm},
      {"mocap/cmu-bvh/02_04.bvh", 484, 120, 57, 14, 132, "hip", kDazRoot, kZxy, "cm", kCm},
      {"mocap/cmu-bvh/13_26.bvh", 3029, 120, 38, 7, 96, "Hips", kDazRoot, kZyx, "cmu", kCmu},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", 187, 30, 27, 5, 132, "joint_Root", kBandai, kBandai,
       "cm", kCm},
      {"mocap/bandai/dataset-2_raise-up-both-hands_normal_001.bvh", 51, 30, 27, 5, 132, "joint_Root", kBandai, kBandai,
       "cm", kCm},
      {"mocap/bandai/dataset-1_bow_normal_001.bvh", 138, 30, 27, 5, 132, "joint_Root", kBandai, kBandai, "cm", kCm},
      {"mocap/bandai/dataset-1_punch_normal_001.bvh", 224, 30, 27, 5, 132, "joint_Root", kBandai, kBandai, "cm", kCm},
  };
  return c;
}

TEST(BvhCorpus, HeaderFramesRatesJointsChannelsUnits) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const Clip& c : clips()) {
    SCOPED_TRACE(c.file);
    const SkeletonMotion m = readBvhFile(corpus + "/" + c.file);
    validateSkeletonMotion(m);
    EXPECT_EQ(m.num_frames, c.frames);
    EXPECT_EQ(m.rate, c.rate);
    EXPECT_EQ(m.jointCount(), c.joints);
    int ends = 0, channels = 0;
    for (const auto& j : m.joints) {
      ends += j.end_site;
      channels += static_cast<int>(j.channels.size());
    }
    EXPECT_EQ(ends, c.end_sites);
    EXPECT_EQ(channels, c.channels);
    EXPECT_EQ(m.joints[0].name, c.root);
    EXPECT_EQ(m.joints[0].channels, c.root_channels);
    for (size_t j = 1; j < m.joints.size(); ++j)
      if (!m.joints[j].end_site) EXPECT_EQ(m.joints[j].channels, c.joint_channels) << m.joints[j].name;
    EXPECT_EQ(m.units.length_unit, c.unit);
    EXPECT_EQ(m.units.length_origin, "guessed");
    EXPECT_DOUBLE_EQ(m.units.metres_per_unit, c.metres_per_unit);
    EXPECT_EQ(m.units.up, UpAxis::Y);
    // Compact storage: one quaternion per joint and one vector per translated joint stay below 2 × the
    // text (1.1-1.7 × on these clips; docs/mocap.md gives the worst case).
    const double bytes = static_cast<double>(m.rotations.capacity() * sizeof(Eigen::Quaterniond) +
                                             m.translations.capacity() * sizeof(Vec3));
    EXPECT_LT(bytes, 2.0 * static_cast<double>(std::filesystem::file_size(corpus + "/" + c.file)));
  }
}

struct Reference {
  const char* file;
  int frame;
  const char* joint;
  Vec3 p;  // file units
  double metres_per_unit;
};

TEST(BvhCorpus, ForwardKinematicsMatchesAnIndependentScript) {
  MRAC_REQUIRE_CORPUS(corpus);
  // Printed by `python3 tests/tools/bvh_fk_reference.py <file> <frame> <joints...>` (own parser,
  // 3x3 matrices per channel): global joint positions in file units.
  const std::vector<Reference> refs = {
      {"mocap/cmu-bvh/13_10.bvh", 1000, "rHand", Vec3(-39.266966, 188.302026, 5.74780231), kCm},
      {"mocap/cmu-bvh/13_10.bvh", 1000, "lFoot_end", Vec3(-29.1648825, 8.44816848, 40.5893475), kCm},
      {"mocap/cmu-bvh/13_10.bvh", 1000, "head", Vec3(-22.0423149, 152.959684, 17.2909412), kCm},
      {"mocap/cmu-bvh/13_26.bvh", 500, "RightHand", Vec3(-6.04842568, 28.6557189, -0.330807145), kCmu},
      {"mocap/cmu-bvh/13_26.bvh", 500, "LeftToeBase_end", Vec3(1.13023787, 0.874476061, 7.70357186), kCmu},
      {"mocap/cmu-bvh/13_26.bvh", 500, "Head", Vec3(1.7517309, 24.9012815, 4.90050149), kCmu},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", 100, "Hand_R",
       Vec3(-35.9092889, 169.151148, 6.93772054), kCm},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", 100, "Toes_L_end",
       Vec3(8.17666513, 4.24840637, 2.48775513), kCm},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", 100, "Head", Vec3(-0.141719025, 140.768885, -1.1980807),
       kCm},
      {"mocap/cmu-bvh/02_01.bvh", 200, "lHand", Vec3(68.1150299, 111.628696, 49.0283717), kCm},
      {"mocap/cmu-bvh/02_01.bvh", 200, "rFoot", Vec3(50.862685, 15.4719501, 52.4674175), kCm},
      {"mocap/cmu-bvh/14_07.bvh", 1500, "rFoot", Vec3(-1.18816667, 20.4921956, -41.2116788), kCm},
      {"mocap/cmu-bvh/14_07.bvh", 1500, "lHand", Vec3(-16.0437919, 111.076068, 17.5259442), kCm},
  };
  std::string loaded;
  SkeletonMotion m;
  std::vector<Pose> X;
  for (const Reference& r : refs) {
    SCOPED_TRACE(std::string(r.file) + " " + r.joint);
    if (loaded != r.file) {
      m = readBvhFile(corpus + "/" + r.file);
      loaded = r.file;
    }
    skeletonForwardKinematics(m, r.frame, X);
    const int j = m.jointIndex(r.joint);
    ASSERT_GE(j, 0);
    EXPECT_LT((X[static_cast<size_t>(j)].p - r.p * r.metres_per_unit).norm(), kReferenceTol);
  }
}

TEST(BvhCorpus, SkippingTheTPoseFrame) {
  MRAC_REQUIRE_CORPUS(corpus);
  const std::string f = corpus + "/mocap/cmu-bvh/13_26.bvh";
  const SkeletonMotion all = readBvhFile(f);
  BvhReadOptions o;
  o.skip_frames = 1;
  const SkeletonMotion cut = readBvhFile(f, o);
  ASSERT_EQ(cut.num_frames, all.num_frames - 1);
  for (int j = 0; j < all.jointCount(); ++j) EXPECT_EQ(cut.rotation(0, j).coeffs(), all.rotation(1, j).coeffs());
  EXPECT_EQ(cut.rootTranslation(0), all.rootTranslation(1));
  // Frame 0 of the cgspeed clips is the T-pose: arms level with the shoulders.
  std::vector<Pose> X;
  skeletonForwardKinematics(all, 0, X);
  const Vec3 arm =
      X[static_cast<size_t>(all.jointIndex("LeftHand"))].p - X[static_cast<size_t>(all.jointIndex("LeftArm"))].p;
  EXPECT_GT(std::abs(arm.x()), 4.0 * std::abs(arm.y()));
}

/// Structure exact, translations exact (same unit), rotations to rounding.
void expectSameMotion(const SkeletonMotion& a, const SkeletonMotion& b, double rot_tol, bool exact_translations) {
  ASSERT_EQ(a.jointCount(), b.jointCount());
  ASSERT_EQ(a.num_frames, b.num_frames);
  ASSERT_EQ(a.num_tracks, b.num_tracks);
  EXPECT_EQ(a.rate, b.rate);
  for (int j = 0; j < a.jointCount(); ++j) {
    const auto &ja = a.joints[static_cast<size_t>(j)], &jb = b.joints[static_cast<size_t>(j)];
    EXPECT_EQ(ja.name, jb.name);
    EXPECT_EQ(ja.parent, jb.parent);
    EXPECT_EQ(ja.end_site, jb.end_site);
    EXPECT_EQ(ja.track, jb.track);
    EXPECT_EQ(ja.channels, jb.channels) << ja.name;
    if (exact_translations)
      EXPECT_EQ(ja.offset, jb.offset) << ja.name;
    else
      EXPECT_LT((ja.offset - jb.offset).norm(), kRoundTripM) << ja.name;
  }
  double worst_rot = 0, worst_t = 0;
  for (int f = 0; f < a.num_frames; ++f)
    for (int j = 0; j < a.jointCount(); ++j)
      worst_rot = std::max(worst_rot, a.rotation(f, j).angularDistance(b.rotation(f, j)));
  for (size_t k = 0; k < a.translations.size(); ++k) {
    if (exact_translations) EXPECT_EQ(a.translations[k], b.translations[k]);
    worst_t = std::max(worst_t, (a.translations[k] - b.translations[k]).norm());
  }
  EXPECT_LT(worst_rot, rot_tol);
  EXPECT_LT(worst_t, kRoundTripM);
  std::vector<Pose> Xa, Xb;
  double worst_p = 0;
  for (int f = 0; f < a.num_frames; f += std::max(1, a.num_frames / 50)) {
    skeletonForwardKinematics(a, f, Xa);
    skeletonForwardKinematics(b, f, Xb);
    for (size_t j = 0; j < Xa.size(); ++j) worst_p = std::max(worst_p, (Xa[j].p - Xb[j].p).norm());
  }
  EXPECT_LT(worst_p, kRoundTripM);
}

TEST(BvhCorpus, RoundTripThroughTheWriter) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const Clip& c : clips()) {
    SCOPED_TRACE(c.file);
    const SkeletonMotion a = readBvhFile(corpus + "/" + c.file);
    // In metres: every length reads back bit for bit.
    formats::BvhWriteOptions w;
    w.metres_per_unit = 1.0;
    BvhReadOptions r;
    r.metres_per_unit = 1.0;
    const std::string text = writeBvhString(a, w);
    SkeletonMotion b = readBvhString(text, "written");
    b = readBvhString(text, "written", r);
    expectSameMotion(a, b, kRoundTripRad, true);
    // Writing again what was read back gives the same file up to the last digits of the angles.
    const SkeletonMotion c2 = readBvhString(writeBvhString(b, w), "rewritten", r);
    expectSameMotion(b, c2, kRoundTripRad, true);
    // In the source unit (the default), lengths to rounding.
    const SkeletonMotion d = readBvhString(writeBvhString(a), "written in source units");
    expectSameMotion(a, d, kRoundTripRad, false);
  }
}

// A hand-written file with the variants real files use: tabs, CRLF, '{' on the header line, names
// with spaces, a joint with 2 rotation channels, position channels on a non-root joint, an End Site
// written "End Site {", Y-only position, blank lines in the motion block, exponents and a leading '.'.
const char* kVariant =
    "HIERARCHY\r\n"
    "ROOT Hips {\r\n"
    "\tOFFSET 0 0 0\r\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\r\n"
    "\tJOINT Left Up Leg\r\n"
    "\t{\r\n"
    "\t\tOFFSET 10 -5 0\r\n"
    "\t\tCHANNELS 2 xrotation ZROTATION\r\n"
    "\t\tEnd Site {\r\n"
    "\t\t\tOFFSET 0 -40 0\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "\tJOINT Spine {\n"
    "\t\tOFFSET 0 20 0\n"
    "\t\tCHANNELS 4 Yposition Xrotation Yrotation Zrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 30 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames:\t3\n"
    "Frame Time: .0333333\n"
    "1 90 2 0 0 0 0 0 22 0 0 0\n"
    "\n"
    "1.5 90 2 90 0 0 45 0 2.2e1 0 0 0\n"
    "1.5 90 2 90 0 0 45 90 22 0 -90 0\n";

TEST(Bvh, HandWrittenVariants) {
  BvhReadOptions o;
  o.metres_per_unit = kCm;
  const SkeletonMotion m = readBvhString(kVariant, "variant.bvh", o);
  validateSkeletonMotion(m);
  ASSERT_EQ(m.jointCount(), 5);
  EXPECT_EQ(m.joints[1].name, "Left Up Leg");
  EXPECT_EQ(m.joints[2].name, "Left Up Leg_end");
  EXPECT_EQ(m.joints[3].name, "Spine");
  EXPECT_EQ(m.num_frames, 3);
  EXPECT_EQ(m.rate, 30.0);
  EXPECT_EQ(m.joints[1].channels, chans({Channel::Xrotation, Channel::Zrotation}));
  EXPECT_EQ(m.joints[3].track, 1);
  EXPECT_EQ(m.units.length_origin, "option");
  std::vector<Pose> X;
  // Frame 0: root at (1, 90, 2) cm; the spine's Yposition 22 replaces the OFFSET's 20.
  skeletonForwardKinematics(m, 0, X);
  EXPECT_LT((X[3].p - Vec3(0.01, 1.12, 0.02)).norm(), 1e-15);
  EXPECT_LT((X[4].p - Vec3(0.01, 1.42, 0.02)).norm(), 1e-15);
  EXPECT_LT((X[2].p - Vec3(0.11, 0.45, 0.02)).norm(), 1e-15);
  // Frame 1: root yawed 90° about y; the leg's Xrotation 45 swings the foot forward.
  skeletonForwardKinematics(m, 1, X);
  const Vec3 hip = Vec3(0.015, 0.90, 0.02) + Vec3(0, 0, -0.10) + Vec3(0, -0.05, 0);  // Ry(90)(10,0,0) = (0,0,-10)
  EXPECT_LT((X[1].p - hip).norm(), 1e-12);
  // leg tip: Ry(90) Rx(45) (0,-40,0) = Ry(90) (0, -28.28, -28.28) = (-28.28, -28.28, 0)
  const double s = 40.0 / std::sqrt(2.0) * kCm;
  EXPECT_LT((X[2].p - (hip + Vec3(-s, -s, 0))).norm(), 1e-12);
  // Frame 2: the leg's Zrotation 90 then applies after Xrotation 45 (R = Rx Rz).
  skeletonForwardKinematics(m, 2, X);
  const Mat3 R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix() *
                 Eigen::AngleAxisd(M_PI / 4, Vec3::UnitX()).toRotationMatrix() *
                 Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((X[2].p - (hip + R * Vec3(0, -0.40, 0))).norm(), 1e-12);

  // The writer keeps the 2-channel layout where it fits, and the round trip holds.
  formats::BvhWriteOptions w;
  w.metres_per_unit = 1.0;
  BvhReadOptions r;
  r.metres_per_unit = 1.0;
  const SkeletonMotion back = readBvhString(writeBvhString(m, w), "back", r);
  expectSameMotion(m, back, kRoundTripRad, true);
}

TEST(Bvh, WriterWidensALayoutThatCannotHoldTheRotation) {
  BvhReadOptions o;
  o.metres_per_unit = 1.0;
  SkeletonMotion m = readBvhString(kVariant, "variant.bvh", o);
  m.rotation(1, 1) = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitY()));  // not in the x-z layout
  formats::BvhWriteOptions w;
  w.metres_per_unit = 1.0;
  const SkeletonMotion back = readBvhString(writeBvhString(m, w), "back", o);
  EXPECT_EQ(back.joints[1].channels, chans({Channel::Xrotation, Channel::Zrotation, Channel::Yrotation}));
  EXPECT_LT(back.rotation(1, 1).angularDistance(m.rotation(1, 1)), kRoundTripRad);
}

TEST(Bvh, UnitGuessAndOverride) {
  // The same skeleton written in metres, centimetres and inches is recognised as such.
  auto skeleton = [](double scale) {
    std::ostringstream s;
    s << "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    s << "JOINT leg\n{\nOFFSET 0 " << -0.1 * scale << " 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    s << "End Site\n{\nOFFSET 0 " << -0.9 * scale << " 0\n}\n}\n";
    s << "JOINT arm\n{\nOFFSET 0 " << 0.5 * scale << " 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    s << "End Site\n{\nOFFSET " << 0.7 * scale
      << " 0 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0 0 0 0 0 0 0\n";
    return s.str();
  };
  EXPECT_EQ(readBvhString(skeleton(1.0), "m.bvh").units.length_unit, "m");
  EXPECT_EQ(readBvhString(skeleton(100.0), "cm.bvh").units.length_unit, "cm");
  EXPECT_EQ(readBvhString(skeleton(1 / 0.0254), "in.bvh").units.length_unit, "inch");
  const SkeletonMotion cm = readBvhString(skeleton(100.0), "cm.bvh");
  EXPECT_NEAR(cm.joints[1].offset.y(), -0.1, 1e-15);
  BvhReadOptions o;
  o.metres_per_unit = 0.001;
  o.up = UpAxis::Z;
  const SkeletonMotion mm = readBvhString(skeleton(100.0), "mm.bvh", o);
  EXPECT_NEAR(mm.joints[1].offset.y(), -0.01, 1e-15);
  EXPECT_EQ(mm.units.length_unit, "mm");
  EXPECT_EQ(mm.units.up, UpAxis::Z);
}

// ---- malformed inputs: each names the file and the line -----------------------------------------

const char* kHeader =
    "HIERARCHY\n"  // 1
    "ROOT hip\n"  // 2
    "{\n"  // 3
    "  OFFSET 0 0 0\n"  // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"  // 5
    "  JOINT knee\n"  // 6
    "  {\n"  // 7
    "    OFFSET 0 -40 0\n"  // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"  // 9
    "    End Site\n"  // 10
    "    {\n"  // 11
    "      OFFSET 0 -40 0\n"  // 12
    "    }\n"  // 13
    "  }\n"  // 14
    "}\n"  // 15
    "MOTION\n";  // 16

struct Bad {
  const char* name;
  std::string text;
  long line;
  const char* says;  // a fragment of the message
};

std::vector<Bad> badFiles() {
  const std::string h = kHeader;
  const std::string good_frame = "0 90 0 0 0 0 0 0 0\n";
  return {
      {"truncated motion block", h + "Frames: 3\nFrame Time: 0.01\n" + good_frame + good_frame, 20, "truncated motion"},
      {"wrong number of values", h + "Frames: 2\nFrame Time: 0.01\n" + good_frame + "0 90 0 0 0 0 0 0\n", 20,
       "expected 9 values"},
      {"too many values", h + "Frames: 1\nFrame Time: 0.01\n0 90 0 0 0 0 0 0 0 7\n", 19, "got more"},
      {"NaN", h + "Frames: 2\nFrame Time: 0.01\n" + good_frame + "0 90 0 0 nan 0 0 0 0\n", 20, "not a finite number"},
      {"infinity", h + "Frames: 1\nFrame Time: 0.01\n0 90 0 0 0 0 0 -inf 0\n", 19, "not a finite number"},
      {"not a number", h + "Frames: 1\nFrame Time: 0.01\n0 90 0 0 0 x1 0 0 0\n", 19, "expected a number"},
      {"unknown channel",
       "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Wrotation Yrotation\n}\nMOTION\n", 5,
       "unknown channel 'Wrotation'"},
      {"hierarchy does not close before MOTION",
       "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  JOINT a\n  {\n    OFFSET "
       "0 1 0\n"
       "MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n",
       9, "opened at line 7"},
      {"file ends inside the hierarchy", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n", 4, "not closed"},
      {"absurd frame count", h + "Frames: 1000000000\nFrame Time: 0.01\n" + good_frame, 17, "at most"},
      {"negative frame count", h + "Frames: -5\nFrame Time: 0.01\n", 17, "frame count"},
      {"zero frame time", h + "Frames: 1\nFrame Time: 0\n" + good_frame, 18, "positive frame time"},
      {"missing Frames line", h + "Frame Time: 0.01\n" + good_frame, 17, "expected 'Frames: ...'"},
      {"OFFSET with two numbers",
       "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n}\n", 4,
       "OFFSET needs 3 numbers"},
      {"CHANNELS count larger than the names",
       "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation\n}\n", 5, "lists only 2"},
      {"CHANNELS count smaller than the names",
       "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 2 Zrotation Xrotation Yrotation\n}\n", 5,
       "followed by more"},
      {"duplicate channel", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Zrotation\n}\n",
       5, "appears twice"},
      {"stray closing brace", h.substr(0, h.size() - 7) + "}\nMOTION\n", 16, "unexpected '}'"},
      {"more frames than declared", h + "Frames: 1\nFrame Time: 0.01\n" + good_frame + good_frame, 20,
       "more frame lines"},
      {"duplicate joint names", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  JOINT hip\n  {\n    OFFSET 0 1 0\n  }\n}\n",
       5, "duplicate joint name"},
      {"no HIERARCHY", "ROOT hip\n", 1, "expected HIERARCHY"},
      {"empty file", "", 0, "empty file"},
      {"joint without OFFSET", "HIERARCHY\nROOT hip\n{\n  CHANNELS 3 Zrotation Xrotation Yrotation\n}\n", 5,
       "has no OFFSET"},
      {"JOINT without a name", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  JOINT\n", 5, "without a name"},
  };
}

TEST(BvhErrors, EachMalformedInputNamesFileAndLine) {
  for (const Bad& b : badFiles()) {
    SCOPED_TRACE(b.name);
    try {
      readBvhString(b.text, "bad.bvh");
      ADD_FAILURE() << "no error for: " << b.name;
    } catch (const MocapError& e) {
      EXPECT_EQ(e.file(), "bad.bvh");
      EXPECT_EQ(e.line(), b.line) << e.what();
      const std::string where = b.line > 0 ? "bad.bvh:" + std::to_string(b.line) + ": " : "bad.bvh: ";
      EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos) << e.what();
    }
  }
}

TEST(BvhErrors, AbsurdFrameCountOnAStreamOfUnknownSize) {
  std::istringstream in(std::string(kHeader) + "Frames: 1000000000\nFrame Time: 0.01\n0 90 0 0 0 0 0 0 0\n");
  try {
    formats::readBvh(in, "stream.bvh");  // no size hint: the max_frames cap refuses it
    ADD_FAILURE() << "no error";
  } catch (const MocapError& e) {
    EXPECT_EQ(e.line(), 17);
    EXPECT_NE(std::string(e.what()).find("max_frames"), std::string::npos) << e.what();
  }
}

TEST(BvhErrors, MissingFile) { EXPECT_THROW(readBvhFile("/nonexistent/clip.bvh"), MocapError); }

}  // namespace
}  // namespace mrac
