// ASF/AMC reader: the CMU corpus clips (skipped without the corpus), a hand-computed skeleton for the
// rotation conventions, and malformed inputs.
#include <cmath>

#include "mrac/formats/asf_amc_reader.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "test_util.hpp"

namespace mrac {
namespace {

using formats::AsfAmcReadOptions;
using formats::AsfSkeleton;

// Reference tips printed by tests/tools/asf_amc_fk_reference.py with 9 significant digits.
constexpr double kReferenceTol = 1e-8;  // metres
constexpr double kExact = 1e-12;  // hand-computed positions (metres)
constexpr double kCmu = 0.0254 / 0.45;  // CMU: lengths are inches / 0.45
constexpr double kDeg = M_PI / 180.0;

TEST(AsfAmcCorpus, UnitsAxesDofsAndFrames) {
  MRAC_REQUIRE_CORPUS(corpus);
  const std::string dir = corpus + "/mocap/cmu-asfamc/";
  const AsfSkeleton sk = formats::readAsfFile(dir + "07-walk.asf");
  EXPECT_EQ(sk.length, 0.45);
  EXPECT_TRUE(sk.degrees);
  EXPECT_DOUBLE_EQ(sk.metres_per_unit, kCmu);
  EXPECT_NEAR(sk.metres_per_unit, 0.056444, 1e-6);  // the corpus README's factor
  ASSERT_EQ(sk.bones.size(), 30u);
  ASSERT_EQ(sk.root_order.size(), 6u);
  for (int k = 0; k < 6; ++k) {  // TX TY TZ RX RY RZ
    EXPECT_EQ(sk.root_order[static_cast<size_t>(k)].rotation, k >= 3);
    EXPECT_EQ(sk.root_order[static_cast<size_t>(k)].axis, k % 3);
  }
  auto bone = [&](const char* n) -> const formats::AsfBone& { return sk.bones[static_cast<size_t>(sk.boneIndex(n))]; };
  EXPECT_EQ(bone("lfemur").parent, sk.boneIndex("lhipjoint"));
  EXPECT_EQ(bone("lhipjoint").parent, -1);
  EXPECT_LT((bone("lfemur").axis - Vec3(0, 0, 20 * kDeg)).norm(), kExact);
  EXPECT_LT((bone("lhumerus").axis - Vec3(180 * kDeg, -30 * kDeg, -90 * kDeg)).norm(), kExact);
  EXPECT_EQ(bone("lhumerus").axis_order, (std::array<int, 3>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(bone("lfemur").length, 6.92462);
  auto axes = [](const formats::AsfBone& b) {
    std::vector<int> a;
    for (const auto& d : b.dofs) a.push_back(d.axis);
    return a;
  };
  EXPECT_EQ(axes(bone("lfemur")), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(axes(bone("lfoot")), (std::vector<int>{0, 2}));
  EXPECT_EQ(axes(bone("lclavicle")), (std::vector<int>{1, 2}));
  EXPECT_EQ(axes(bone("lwrist")), (std::vector<int>{1}));
  EXPECT_TRUE(bone("lhipjoint").dofs.empty());

  struct Clip {
    const char* asf;
    const char* amc;
    int frames;  // corpus README
  };
  for (const Clip& c : {Clip{"07-walk.asf", "07_05-walk.amc", 517}, Clip{"131-dance.asf", "131_04-dance.amc", 1086}}) {
    SCOPED_TRACE(c.amc);
    const SkeletonMotion m = formats::readAsfAmcFiles(dir + c.asf, dir + c.amc);
    validateSkeletonMotion(m);
    EXPECT_EQ(m.num_frames, c.frames);
    EXPECT_EQ(m.rate, 120.0);
    // root + 30 bones + an end site on each of the 7 leaf bones (toes, head, fingers, thumbs).
    EXPECT_EQ(m.jointCount(), 38);
    EXPECT_EQ(m.joints[0].name, "root");
    EXPECT_EQ(m.num_tracks, 1);
    EXPECT_EQ(m.units.length_unit, "cmu");
    EXPECT_EQ(m.units.length_origin, "declared");
    EXPECT_EQ(m.units.up, UpAxis::Y);
    EXPECT_GE(m.jointIndex("head_end"), 0);
  }
  AsfAmcReadOptions o;
  o.rate = 60;
  o.skip_frames = 17;
  const SkeletonMotion m = formats::readAsfAmcFiles(dir + "07-walk.asf", dir + "07_05-walk.amc", o);
  EXPECT_EQ(m.rate, 60.0);
  EXPECT_EQ(m.num_frames, 500);
}

TEST(AsfAmcCorpus, ForwardKinematicsMatchesAnIndependentScript) {
  MRAC_REQUIRE_CORPUS(corpus);
  const std::string dir = corpus + "/mocap/cmu-asfamc/";
  // `python3 tests/tools/asf_amc_fk_reference.py <asf> <amc> <frame> <bones>` (bone-tip
  // formulation of mocapPlayer): a bone's tip is the joint at the start of its child bone (or its
  // "_end" joint). AMC frame numbers start at 1.
  struct Ref {
    const char* joint;
    Vec3 tip;
  };
  {
    const SkeletonMotion m = formats::readAsfAmcFiles(dir + "07-walk.asf", dir + "07_05-walk.amc");
    std::vector<Pose> X;
    skeletonForwardKinematics(m, 100 - 1, X);
    for (const Ref& r : {Ref{"lhand", Vec3(13.3010183, 15.8241703, -18.9600856)},  // tip of lwrist
                         Ref{"rtoes", Vec3(7.59556646, 0.986322023, -18.2502755)},  // tip of rfoot
                         Ref{"head_end", Vec3(9.26568476, 27.2958353, -24.4970022)}}) {
      SCOPED_TRACE(r.joint);
      EXPECT_LT((X[static_cast<size_t>(m.jointIndex(r.joint))].p - r.tip * kCmu).norm(), kReferenceTol);
    }
  }
  {
    const SkeletonMotion m = formats::readAsfAmcFiles(dir + "131-dance.asf", dir + "131_04-dance.amc");
    std::vector<Pose> X;
    skeletonForwardKinematics(m, 500 - 1, X);
    for (const Ref& r : {Ref{"rhand", Vec3(9.59459011, 17.9422971, -4.28920141)},  // tip of rwrist
                         Ref{"ltoes_end", Vec3(7.97699743, 0.983955448, -4.51317404)}}) {  // tip of ltoes
      SCOPED_TRACE(r.joint);
      EXPECT_LT((X[static_cast<size_t>(m.jointIndex(r.joint))].p - r.tip * kCmu).norm(), kReferenceTol);
    }
  }
}

// A two-bone skeleton in inches (length 1.0) whose motion is worked out by hand below: the root order
// is RZ RY RX, the upper bone's frame is turned 90° about z (axis 0 0 90 XYZ) and its dofs are listed
// "rz rx" (applied in that order about fixed axes: M = Rx Rz).
const char* kAsf =
    "# a comment line\n"
    ":version 1.10\n"
    ":name test\n"
    ":units\n"
    "  mass 1.0\n"
    "  length 1.0\n"
    "  angle deg\n"
    ":documentation\n"
    "  free text, ignored\n"
    ":root\n"
    "   order TX TY TZ RZ RY RX\n"
    "   axis XYZ\n"
    "   position 0 0 0\n"
    "   orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n"
    "     id 1\n"
    "     name upper\n"
    "     direction 1 0 0\n"
    "     length 10\n"
    "     axis 0 0 90 XYZ\n"
    "     dof rz rx\n"
    "     limits (-90.0 90.0)\n"
    "            (-90.0 90.0)\n"
    "  end\n"
    "  begin\n"
    "     id 2\n"
    "     name lower\n"
    "     direction 0 -1 0\n"
    "     length 5\n"
    "     axis 0 0 0 XYZ\n"
    "     dof ry\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root upper\n"
    "    upper lower\n"
    "  end\n";

const char* kAmc =
    "#!OML:ASF test.asf\n"
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 90 0 0\n"
    "upper 90 0\n"
    "lower 0\n"
    "2\n"
    "root 0 0 0 0 0 0\n"
    "upper 0 90\n"
    "lower 90\n"
    "3\n"
    "root 0 0 0 0 0 0\n"
    "lower 0\n"  // bones may come in any order
    "upper 90 90\n";

TEST(AsfAmc, HandComputedConventions) {
  const AsfSkeleton sk = formats::readAsfString(kAsf, "test.asf");
  EXPECT_DOUBLE_EQ(sk.metres_per_unit, 0.0254);
  const SkeletonMotion m = formats::readAmcString(sk, kAmc, "test.amc");
  validateSkeletonMotion(m);
  ASSERT_EQ(m.jointCount(), 4);  // root, upper, lower, lower_end
  EXPECT_EQ(m.joints[3].name, "lower_end");
  EXPECT_EQ(m.units.length_unit, "inch");
  ASSERT_EQ(m.num_frames, 3);
  const double in = 0.0254;
  std::vector<Pose> X;
  // Frame 1: root at (1,2,3) turned Rz(90); upper: C Rz(90) Cᵀ = Rz(90), global Rz(180):
  // lower at (1,2,3) + Rz(180)(10,0,0) = (-9,2,3); tip (-9,2,3) + Rz(180)(0,-5,0) = (-9,7,3).
  skeletonForwardKinematics(m, 0, X);
  EXPECT_LT((X[1].p - Vec3(1, 2, 3) * in).norm(), kExact);
  EXPECT_LT((X[2].p - Vec3(-9, 2, 3) * in).norm(), kExact);
  EXPECT_LT((X[3].p - Vec3(-9, 7, 3) * in).norm(), kExact);
  // Frame 2: upper rx 90 in its frame: C Rx(90) Cᵀ = Ry(90) in global axes → lower at (0,0,-10);
  // lower ry 90: global Ry(180) → tip (0,0,-10) + (0,-5,0).
  skeletonForwardKinematics(m, 1, X);
  EXPECT_LT((X[2].p - Vec3(0, 0, -10) * in).norm(), kExact);
  EXPECT_LT((X[3].p - Vec3(0, -5, -10) * in).norm(), kExact);
  // Frame 3: dofs "rz rx" = 90 90 → M = Rx(90) Rz(90): C M Cᵀ (10,0,0) = (0,10,0). (Rz Rx would give (0,0,-10).)
  skeletonForwardKinematics(m, 2, X);
  EXPECT_LT((X[2].p - Vec3(0, 10, 0) * in).norm(), kExact);

  // :RADIANS in the AMC, and a unit override.
  const std::string rad = "1\nroot 0 0 0 0 0 0\nupper 0 1.5707963267948966\nlower 0\n";
  AsfAmcReadOptions o;
  o.metres_per_unit = 0.01;
  const SkeletonMotion r = formats::readAmcString(sk, std::string(":RADIANS\n") + rad, "rad.amc", o);
  skeletonForwardKinematics(r, 0, X);
  EXPECT_LT((X[2].p - Vec3(0, 0, -0.10)).norm(), kExact);
  EXPECT_EQ(r.units.length_origin, "option");
}

/// The line number of the first line of `text` containing `needle`.
long lineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

struct Bad {
  const char* name;
  std::string asf, amc;  // amc empty: the ASF itself is broken
  long line;
  const char* says;
};

TEST(AsfAmcErrors, EachMalformedInputNamesFileAndLine) {
  const std::string asf = kAsf, amc = kAmc;
  std::vector<Bad> bad = {
      {"AMC: unknown bone", asf, replaced(amc, "lower 90", "elbow 90"), 0, "unknown bone 'elbow'"},
      {"AMC: wrong number of values", asf, replaced(amc, "upper 0 90", "upper 0 90 4"), 0, "the line has more values"},
      {"AMC: too few values", asf, replaced(amc, "upper 0 90", "upper 0"), 0, "the line has 1 values"},
      {"AMC: NaN", asf, replaced(amc, "upper 0 90", "upper nan 90"), 0, "not a finite number"},
      {"AMC: frame lacks a bone", asf, replaced(amc, "lower 90\n", ""), 0, "no line for bone 'lower'"},
      {"AMC: frame numbers jump", asf, replaced(amc, "3\n", "5\n"), 0, "does not follow 2"},
      {"AMC: truncated last frame", asf, replaced(amc, "upper 90 90\n", ""), 0, "the file ends inside frame 3"},
      {"AMC: bone before a frame number", asf, replaced(amc, "1\nroot 1 2 3", "root 1 2 3"), 0,
       "expected a frame number"},
      {"AMC: bone twice in a frame", asf, replaced(amc, "lower 0\nupper", "upper 1 1\nupper"), 0, "appears twice"},
      {"ASF: unknown dof", replaced(asf, "dof rz rx", "dof rz rw"), "", 0, "unknown dof 'rw'"},
      {"ASF: translation dof", replaced(asf, "dof ry", "dof ry tx"), "", 0, "not supported"},
      {"ASF: unknown bone in the hierarchy", replaced(asf, "upper lower", "upper lowr"), "", 0, "unknown bone 'lowr'"},
      {"ASF: bone not connected", replaced(asf, "    upper lower\n", ""), "", 0, "not connected to the root"},
      {"ASF: angle unit", replaced(asf, "angle deg", "angle grad"), "", 0, "expected angle 'deg' or 'rad'"},
      {"ASF: unclosed bone block", replaced(asf, "     dof ry\n  end\n", "     dof ry\n"), "", 0,
       "inside the bone block"},
      {"ASF: root order missing", replaced(asf, "   order TX TY TZ RZ RY RX\n", ""), "", 0, "no :root order"},
      {"ASF: bad axis order", replaced(asf, "axis 0 0 90 XYZ", "axis 0 0 90 XXY"), "", 0, "axis order"},
      {"ASF: bone without length", replaced(asf, "     length 5\n", ""), "", 0, "has no length"},
  };
  // Lines: where the fault is (for a missing line: where it was expected to be noticed).
  bad[0].line = lineOf(bad[0].amc, "elbow 90");
  bad[1].line = lineOf(bad[1].amc, "upper 0 90 4");
  bad[2].line = lineOf(bad[2].amc, "upper 0\n");
  bad[3].line = lineOf(bad[3].amc, "upper nan");
  bad[4].line = lineOf(bad[4].amc, "2\n");  // the frame's header line
  bad[5].line = lineOf(bad[5].amc, "5\n");
  bad[6].line = static_cast<long>(std::count(bad[6].amc.begin(), bad[6].amc.end(), '\n'));  // the last line
  bad[7].line = lineOf(bad[7].amc, "root 1 2 3");
  bad[8].line = lineOf(bad[8].amc, "upper 90 90");
  bad[9].line = lineOf(bad[9].asf, "dof rz rw");
  bad[10].line = lineOf(bad[10].asf, "dof ry tx");
  bad[11].line = lineOf(bad[11].asf, "upper lowr");
  bad[12].line = lineOf(bad[12].asf, "name lower") - 2;  // the bone's "begin"
  bad[13].line = lineOf(bad[13].asf, "angle grad");
  bad[14].line = lineOf(bad[14].asf, ":hierarchy");
  bad[15].line = static_cast<long>(std::count(bad[15].asf.begin(), bad[15].asf.end(), '\n'));
  bad[16].line = lineOf(bad[16].asf, "XXY");
  bad[17].line = lineOf(bad[17].asf, "dof ry") + 1;  // the bone's "end"
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.name);
    const std::string file = b.amc.empty() ? "bad.asf" : "bad.amc";
    try {
      const AsfSkeleton sk = formats::readAsfString(b.asf, "bad.asf");
      if (b.amc.empty()) {
        ADD_FAILURE() << "no error";
        continue;
      }
      formats::readAmcString(sk, b.amc, "bad.amc");
      ADD_FAILURE() << "no error";
    } catch (const MocapError& e) {
      EXPECT_EQ(e.file(), file) << e.what();
      EXPECT_EQ(e.line(), b.line) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(file + ":" + std::to_string(b.line) + ": ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos) << e.what();
    }
  }
}

TEST(AsfAmcErrors, MissingFiles) { EXPECT_THROW(formats::readAsfFile("/nonexistent/a.asf"), MocapError); }

}  // namespace
}  // namespace mrac
