// Retargeting: every corpus clip (skipped without the corpus) and the project's demo clip onto the
// bundled ASIMO-class robot (and H1 / TALOS for one clip): naming tables, heading, ground, centring,
// robot-scale distances, continuity, the reference pose, overrides, the up axis, no allocation.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "mrac/formats/asf_amc_reader.hpp"
#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "test_util.hpp"

extern "C" void* __libc_malloc(size_t);
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace
extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(n);
}

namespace mrac {
namespace {

constexpr double kExact = 1e-12;  // metres / rotation-matrix entries: identities of the construction
constexpr double kMaxSpeed = 8.0;  // m/s, robot scale: faster than any landmark of these clips (≤ 6.4)
constexpr double kPlantedDrift = 0.03;  // m: how far a planted foot's ankle target may wander
constexpr double kArmsDownReach = 0.85;  // shoulder–hand distance / arm length at a relaxed reference pose

int L(Landmark l) { return static_cast<int>(l); }

const Robot& asimo() {
  static const Robot r = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  return r;
}

struct Clip {
  const char* file;  // BVH, or ASF with `amc`
  const char* amc;
  int skip;  // frames dropped at the start (cgspeed: T-pose; DAZ: also 7 settling frames)
  const char* naming;
  bool planted;  // both feet stay down
  bool arms_down;  // arms hang at the reference frame
};

// cgspeed DAZ clips: frame 0 is a T-pose and frames 1-4 swing the arms down at 12-28 m/s, 5-7 still
// jitter (a conversion artefact, docs/mocap.md), so the first 8 frames are dropped; the MotionBuilder
// clip only has the T-pose frame.
const std::vector<Clip>& clips() {
  static const std::vector<Clip> c = {
      {"mocap/cmu-bvh/13_10.bvh", nullptr, 8, "cgspeed-daz", false, false},
      {"mocap/cmu-bvh/14_07.bvh", nullptr, 8, "cgspeed-daz", false, false},
      {"mocap/cmu-bvh/02_01.bvh", nullptr, 8, "cgspeed-daz", false, false},
      {"mocap/cmu-bvh/02_04.bvh", nullptr, 8, "cgspeed-daz", false, false},
      {"mocap/cmu-bvh/13_26.bvh", nullptr, 1, "cgspeed-motionbuilder", false, false},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", nullptr, 0, "bandai-namco", true, true},
      {"mocap/bandai/dataset-2_raise-up-both-hands_normal_001.bvh", nullptr, 0, "bandai-namco", true, true},
      {"mocap/bandai/dataset-1_bow_normal_001.bvh", nullptr, 0, "bandai-namco", true, true},
      {"mocap/bandai/dataset-1_punch_normal_001.bvh", nullptr, 0, "bandai-namco", false, false},
      {"mocap/cmu-asfamc/07-walk.asf", "mocap/cmu-asfamc/07_05-walk.amc", 0, "cmu-asf", false, true},
      {"mocap/cmu-asfamc/131-dance.asf", "mocap/cmu-asfamc/131_04-dance.amc", 0, "cmu-asf", false, true},
  };
  return c;
}

SkeletonMotion load(const std::string& dir, const Clip& c) {
  if (c.amc) {
    formats::AsfAmcReadOptions o;
    o.skip_frames = c.skip;
    return formats::readAsfAmcFiles(dir + "/" + c.file, dir + "/" + c.amc, o);
  }
  formats::BvhReadOptions o;
  o.skip_frames = c.skip;
  return formats::readBvhFile(dir + "/" + c.file, o);
}

/// The checks every clip must pass; `c` describes what the clip does.
void checkRetargeting(const SkeletonMotion& m, const Robot& robot, const Clip& c) {
  const RetargetModel M = makeRetargetModel(m, robot);
  EXPECT_EQ(M.naming, c.naming);
  const LandmarkMotion lm = retarget(m, robot);
  ASSERT_EQ(lm.frames.size(), static_cast<size_t>(m.num_frames));
  EXPECT_EQ(lm.rate, m.rate);
  EXPECT_EQ(lm.source, m.source);
  const LandmarkFrame& f0 = lm.frames[0];
  for (int l = 0; l < kLandmarkCount; ++l)
    EXPECT_TRUE(f0.valid[static_cast<size_t>(l)]) << landmarkName(static_cast<Landmark>(l));

  // Heading: at the reference frame the normalised human faces +x: the feet point forwards and the
  // left hip is on +y.
  std::vector<Pose> X;
  skeletonForwardKinematics(m, 0, X);
  auto H = [&](int j) { return M.N.act(X[static_cast<size_t>(j)].p); };
  for (Landmark ankle : {Landmark::RAnkle, Landmark::LAnkle}) {
    const int a = M.joint[static_cast<size_t>(L(ankle))];
    Vec3 toe = Vec3::Zero();
    int n = 0;
    for (int j = a + 1; j < m.jointCount() && m.joints[static_cast<size_t>(j)].parent >= a; ++j, ++n) toe += H(j);
    ASSERT_GT(n, 0);
    const Vec3 foot = toe / n - H(a);
    EXPECT_GT(foot.x(), 0.0) << "the foot does not point forwards";
    EXPECT_GT(foot.x(), std::abs(foot.y())) << "the foot points sideways";
  }
  const Vec3 hips =
      H(M.joint[static_cast<size_t>(L(Landmark::LHip))]) - H(M.joint[static_cast<size_t>(L(Landmark::RHip))]);
  EXPECT_GT(hips.y(), 0.0);
  EXPECT_LT(std::abs(hips.x()), 0.5 * hips.y());
  // Ground: the lowest foot joint at z = 0; feet centred on the origin.
  double z_min = 1e9;
  for (Landmark ankle : {Landmark::RAnkle, Landmark::LAnkle}) {
    const int a = M.joint[static_cast<size_t>(L(ankle))];
    for (int j = a; j < m.jointCount() && (j == a || m.joints[static_cast<size_t>(j)].parent >= a); ++j)
      z_min = std::min(z_min, H(j).z());
  }
  EXPECT_NEAR(z_min, 0.0, kExact);
  const Vec3 feet = 0.5 * (H(M.joint[static_cast<size_t>(L(Landmark::RAnkle))]) +
                           H(M.joint[static_cast<size_t>(L(Landmark::LAnkle))]));
  EXPECT_NEAR(feet.x(), 0.0, kExact);
  EXPECT_NEAR(feet.y(), 0.0, kExact);

  // The reference frame is the robot's standing pose for the torso, hips and ankles; the robot's
  // soles stand on z = 0 there, so the ankle targets start at the robot's ankle height.
  for (Landmark l : {Landmark::Pelvis, Landmark::Chest, Landmark::Head, Landmark::RShoulder, Landmark::LShoulder,
                     Landmark::RHip, Landmark::LHip, Landmark::RAnkle, Landmark::LAnkle}) {
    const Pose& P = M.robot_standing[static_cast<size_t>(L(l))];
    EXPECT_LT((f0.p[static_cast<size_t>(L(l))] - P.p).norm(), kExact) << landmarkName(l);
  }
  for (Landmark l : {Landmark::Pelvis, Landmark::Chest, Landmark::Head, Landmark::RHand, Landmark::LHand})
    EXPECT_LT((f0.R[static_cast<size_t>(L(l))] - M.robot_standing[static_cast<size_t>(L(l))].R).norm(), kExact)
        << landmarkName(l);
  EXPECT_LT((f0.R[static_cast<size_t>(L(Landmark::Pelvis))].col(0) - Vec3::UnitX()).norm(), 1e-9)
      << "the robot does not face +x";

  // Robot-scale distances and continuity over the whole clip.
  const double pelvis_z = M.robot_standing[static_cast<size_t>(L(Landmark::Pelvis))].p.z();
  // Nothing further from the pelvis than the robot can reach: its farthest standing landmark plus an arm.
  double extent = 0;
  for (const Pose& P : M.robot_standing) extent = std::max(extent, (P.p - M.robot_standing[0].p).norm());
  extent += M.robot_upper_arm[0] + M.robot_forearm[0];
  double worst_speed = 0, worst_arm = 0, worst_ortho = 0, worst_planted = 0;
  for (size_t k = 0; k < lm.frames.size(); ++k) {
    const LandmarkFrame& F = lm.frames[k];
    for (int s = 0; s < 2; ++s) {
      const Landmark sh = s ? Landmark::LShoulder : Landmark::RShoulder, el = s ? Landmark::LElbow : Landmark::RElbow,
                     ha = s ? Landmark::LHand : Landmark::RHand;
      const double ua = M.robot_upper_arm[static_cast<size_t>(s)], fa = M.robot_forearm[static_cast<size_t>(s)];
      worst_arm = std::max(worst_arm,
                           std::abs((F.p[static_cast<size_t>(L(el))] - F.p[static_cast<size_t>(L(sh))]).norm() - ua));
      worst_arm = std::max(worst_arm,
                           std::abs((F.p[static_cast<size_t>(L(ha))] - F.p[static_cast<size_t>(L(el))]).norm() - fa));
      EXPECT_LE((F.p[static_cast<size_t>(L(ha))] - F.p[static_cast<size_t>(L(sh))]).norm(), ua + fa + kExact);
      const Landmark an = s ? Landmark::LAnkle : Landmark::RAnkle;
      worst_planted =
          std::max(worst_planted, (F.p[static_cast<size_t>(L(an))] - f0.p[static_cast<size_t>(L(an))]).norm());
    }
    for (int l = 0; l < kLandmarkCount; ++l) {
      const Mat3& R = F.R[static_cast<size_t>(l)];
      worst_ortho = std::max(worst_ortho, (R.transpose() * R - Mat3::Identity()).norm());
      EXPECT_LT((F.p[static_cast<size_t>(l)] - F.p[static_cast<size_t>(L(Landmark::Pelvis))]).norm(), extent);
      if (k > 0)
        worst_speed = std::max(
            worst_speed, (F.p[static_cast<size_t>(l)] - lm.frames[k - 1].p[static_cast<size_t>(l)]).norm() * lm.rate);
    }
    EXPECT_GT(F.p[static_cast<size_t>(L(Landmark::Pelvis))].z(), 0.5 * pelvis_z);
    EXPECT_LT(F.p[static_cast<size_t>(L(Landmark::Pelvis))].z(), 1.5 * pelvis_z);
  }
  EXPECT_LT(worst_arm, kExact) << "upper arm and forearm keep the robot's lengths";
  EXPECT_LT(worst_ortho, 1e-12);
  EXPECT_LT(worst_speed, kMaxSpeed) << "a landmark jumps";
  if (c.planted) EXPECT_LT(worst_planted, kPlantedDrift) << "a planted foot moves";
  if (c.arms_down)
    for (Landmark sh : {Landmark::RShoulder, Landmark::LShoulder}) {
      const int s = sh == Landmark::LShoulder;
      const Landmark ha = s ? Landmark::LHand : Landmark::RHand;
      const double reach = (f0.p[static_cast<size_t>(L(ha))] - f0.p[static_cast<size_t>(L(sh))]).norm();
      EXPECT_GT(reach,
                kArmsDownReach * (M.robot_upper_arm[static_cast<size_t>(s)] + M.robot_forearm[static_cast<size_t>(s)]));
      EXPECT_LT(f0.p[static_cast<size_t>(L(ha))].z(), f0.p[static_cast<size_t>(L(sh))].z() - 0.3)
          << "the hand does not hang";
    }
}

TEST(RetargetCorpus, EveryClipOntoTheBundledRobot) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const Clip& c : clips()) {
    SCOPED_TRACE(c.file);
    checkRetargeting(load(corpus, c), asimo(), c);
  }
}

TEST(RetargetCorpus, OtherRobots) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Clip& c = clips()[5];  // Bandai wave
  const SkeletonMotion m = load(corpus, c);
  for (const char* r : {"h1", "talos"}) {
    SCOPED_TRACE(r);
    checkRetargeting(m, formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/" + r), c);
  }
}

TEST(RetargetCorpus, WalksGoForwards) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const Clip& c : {clips()[2], clips()[9]}) {  // 02_01 and 07_05: walking forward
    SCOPED_TRACE(c.file);
    const SkeletonMotion m = load(corpus, c);
    const LandmarkMotion lm = retarget(m, asimo());
    const Vec3 d = lm.frames.back().p[0] - lm.frames.front().p[0];
    EXPECT_GT(d.x(), 0.5) << "pelvis displacement " << d.transpose();
    EXPECT_LT(std::abs(d.y()), 0.3 * d.x());
  }
}

TEST(RetargetCorpus, SegmentLengthsAndScale) {
  MRAC_REQUIRE_CORPUS(corpus);
  // Bandai: thigh 39.08 cm and shank 40.99 cm in the file's offsets.
  const SkeletonMotion m = load(corpus, clips()[5]);
  const RetargetModel M = makeRetargetModel(m, asimo());
  EXPECT_NEAR(M.human_thigh[0], 0.390811, 1e-6);
  EXPECT_NEAR(M.human_shank[1], 0.409854, 1e-6);
  const double robot_leg = 0.5 * (M.robot_thigh[0] + M.robot_shank[0] + M.robot_thigh[1] + M.robot_shank[1]);
  const double human_leg = 0.5 * (M.human_thigh[0] + M.human_shank[0] + M.human_thigh[1] + M.human_shank[1]);
  EXPECT_NEAR(M.leg_scale, robot_leg / human_leg, kExact);
  EXPECT_GT(M.leg_scale, 0.6);
  EXPECT_LT(M.leg_scale, 0.9);
}

// ---- the project's demo clip -------------------------------------------------------------------

const std::string kDemo = std::string(MRAC_DATA_DIR) + "/demo_reach_wave.bvh";

TEST(RetargetDemo, ParsesAndRetargets) {
  const SkeletonMotion m = formats::readBvhFile(kDemo);
  EXPECT_EQ(m.num_frames, 1320);
  EXPECT_EQ(m.rate, 120.0);
  EXPECT_EQ(m.jointCount(), 19 + 5);
  EXPECT_EQ(m.units.length_unit, "cm");
  const Clip c{"demo", nullptr, 0, "cgspeed-daz", true, true};
  checkRetargeting(m, asimo(), c);

  const LandmarkMotion lm = retarget(m, asimo());
  auto at = [&](double t) -> const LandmarkFrame& { return lm.frames[static_cast<size_t>(std::lround(t * lm.rate))]; };
  auto p = [](const LandmarkFrame& F, Landmark l) { return F.p[static_cast<size_t>(L(l))]; };
  // Reaching (3 s): both hands well in front of the chest, near shoulder height.
  for (Landmark h : {Landmark::RHand, Landmark::LHand}) {
    EXPECT_GT(p(at(3.0), h).x(), p(at(3.0), Landmark::Chest).x() + 0.35);
    EXPECT_NEAR(p(at(3.0), h).z(), p(at(3.0), Landmark::RShoulder).z(), 0.12);
  }
  // The torso bends forwards while reaching: the chest moves ahead of the pelvis.
  EXPECT_GT(p(at(3.0), Landmark::Chest).x() - p(at(3.0), Landmark::Pelvis).x(), 0.03);
  // Waving (8 s): the right hand above the right shoulder and moving side to side, the left hanging.
  EXPECT_GT(p(at(8.0), Landmark::RHand).z(), p(at(8.0), Landmark::RShoulder).z() + 0.1);
  EXPECT_LT(p(at(8.0), Landmark::LHand).z(), p(at(8.0), Landmark::LShoulder).z() - 0.3);
  double y_min = 1e9, y_max = -1e9;
  for (double t = 7.5; t < 9.0; t += 1.0 / lm.rate) {
    y_min = std::min(y_min, p(at(t), Landmark::RHand).y());
    y_max = std::max(y_max, p(at(t), Landmark::RHand).y());
  }
  EXPECT_GT(y_max - y_min, 0.1);
  // Feet planted exactly: the legs do not move in this clip.
  for (const LandmarkFrame& F : lm.frames)
    for (Landmark a : {Landmark::RAnkle, Landmark::LAnkle}) EXPECT_LT((p(F, a) - p(lm.frames[0], a)).norm(), kExact);
}

TEST(RetargetDemo, TheGeneratorIsCommittedOutput) {
  // data/demo_reach_wave.bvh is what data/make_demo_clip.py writes; regenerate both together.
  EXPECT_TRUE(std::filesystem::exists(std::string(MRAC_DATA_DIR) + "/make_demo_clip.py"));
  std::ifstream in(kDemo);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "HIERARCHY");
}

// ---- options, overrides and errors -------------------------------------------------------------

TEST(Retarget, OverridesFromOptionsAndRobotConfig) {
  const SkeletonMotion m = formats::readBvhFile(kDemo);
  RetargetOptions o;
  o.landmark_map = {{"chest", "abdomen"}};
  const RetargetModel a = makeRetargetModel(m, asimo(), o);
  EXPECT_EQ(a.joint[static_cast<size_t>(L(Landmark::Chest))], m.jointIndex("abdomen"));
  EXPECT_EQ(a.naming, "cgspeed-daz+overrides");
  Robot r = asimo();
  r.config.landmark_map = {{"head", "neck"}, {"chest", "neck"}};
  const RetargetModel b = makeRetargetModel(m, r, o);  // the options win over the config
  EXPECT_EQ(b.joint[static_cast<size_t>(L(Landmark::Head))], m.jointIndex("neck"));
  EXPECT_EQ(b.joint[static_cast<size_t>(L(Landmark::Chest))], m.jointIndex("abdomen"));

  o.landmark_map = {{"elbow", "abdomen"}};
  EXPECT_THROW(makeRetargetModel(m, asimo(), o), MocapError);
  o.landmark_map = {{"chest", "no_such_joint"}};
  EXPECT_THROW(makeRetargetModel(m, asimo(), o), MocapError);
  o = {};
  o.reference_frame = m.num_frames;
  EXPECT_THROW(makeRetargetModel(m, asimo(), o), MocapError);
}

TEST(Retarget, UnknownNamingSaysWhatIsMissing) {
  SkeletonMotion m = formats::readBvhFile(kDemo);
  for (auto& j : m.joints)
    if (j.name == "rForeArm") j.name = "right_elbow";
  try {
    makeRetargetModel(m, asimo());
    ADD_FAILURE() << "no error";
  } catch (const MocapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no skeleton joint for r_elbow (rForeArm): the naming table matching the most, cgspeed-daz, "
                        "lacks it (the tables tried, with the landmarks each finds: cmu-asf 3, cgspeed-daz 14, "),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("closest joints: r_elbow: right_elbow, "), std::string::npos) << what;
    EXPECT_NE(what.find("--skeleton-map"), std::string::npos) << what;
    EXPECT_NE(what.find("landmark_map"), std::string::npos) << what;
  }
  RetargetOptions o;
  o.landmark_map = {{"r_elbow", "right_elbow"}};
  EXPECT_NO_THROW(makeRetargetModel(m, asimo(), o));
}

// ---- other namings: the demo clip (cgspeed DAZ naming) with its joints renamed --------------------

/// The demo BVH's text with its joints renamed (`names`: DAZ name → new name; the rest kept).
std::string renamedDemo(const std::map<std::string, std::string>& names) {
  std::ifstream in(kDemo);
  std::ostringstream text;
  std::string line;
  while (std::getline(in, line)) {
    for (const char* kw : {"ROOT ", "JOINT "}) {
      const size_t at = line.find(kw);
      if (at == std::string::npos) continue;
      const size_t from = at + std::string(kw).size();
      const size_t to = line.find_first_of(" \t\r{", from);
      const auto it = names.find(line.substr(from, to == std::string::npos ? std::string::npos : to - from));
      if (it != names.end())
        line = line.substr(0, from) + it->second + (to == std::string::npos ? "" : line.substr(to));
    }
    text << line << "\n";
  }
  return text.str();
}

/// DAZ names → LAFAN1 names, each under `prefix` (Mixamo: "mixamorig:").
std::map<std::string, std::string> lafanNames(const std::string& prefix) {
  std::map<std::string, std::string> n = {
      {"hip", "Hips"}, {"abdomen", "Spine1"}, {"chest", "Spine2"}, {"neck", "Neck"}, {"head", "Head"}};
  for (const auto& [s, side] : {std::pair<std::string, std::string>{"r", "Right"}, {"l", "Left"}}) {
    n[s + "Collar"] = side + "Shoulder";
    n[s + "Shldr"] = side + "Arm";
    n[s + "ForeArm"] = side + "ForeArm";
    n[s + "Hand"] = side + "Hand";
    n[s + "Thigh"] = side + "UpLeg";
    n[s + "Shin"] = side + "Leg";
    n[s + "Foot"] = side + "Foot";
  }
  for (auto& [daz, name] : n) name = prefix + name;
  return n;
}

/// Writes `text` as a BVH file of the test's temporary folder and reads it back.
SkeletonMotion writeAndRead(const std::string& name, const std::string& text) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mrac_naming_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  SkeletonMotion m = formats::readBvhFile(path);
  std::filesystem::remove_all(dir);
  return m;
}

/// The largest landmark difference (position + rotation-matrix entries) between two retargetings.
double landmarkDifference(const LandmarkMotion& a, const LandmarkMotion& b) {
  if (a.frames.size() != b.frames.size()) return INFINITY;
  double worst = 0;
  for (size_t k = 0; k < a.frames.size(); ++k)
    for (size_t l = 0; l < static_cast<size_t>(kLandmarkCount); ++l)
      worst =
          std::max(worst, (a.frames[k].p[l] - b.frames[k].p[l]).norm() + (a.frames[k].R[l] - b.frames[k].R[l]).norm());
  return worst;
}

TEST(RetargetNaming, Lafan1MixamoAndXsensSkeletonsRetargetLikeTheCgspeedOne) {
  const SkeletonMotion daz = formats::readBvhFile(kDemo);
  const LandmarkMotion expected = retarget(daz, asimo());
  std::map<std::string, std::string> xsens = {
      {"hip", "Hips"}, {"abdomen", "Chest"}, {"chest", "Chest4"}, {"neck", "Neck"}, {"head", "Head"}};
  for (const auto& [s, side] : {std::pair<std::string, std::string>{"r", "Right"}, {"l", "Left"}}) {
    xsens[s + "Collar"] = side + "Collar";
    xsens[s + "Shldr"] = side + "Shoulder";
    xsens[s + "ForeArm"] = side + "Elbow";
    xsens[s + "Hand"] = side + "Wrist";
    xsens[s + "Thigh"] = side + "Hip";
    xsens[s + "Shin"] = side + "Knee";
    xsens[s + "Foot"] = side + "Ankle";
  }
  const struct {
    const char* file;
    std::map<std::string, std::string> names;
    const char* naming;
  } cases[] = {
      {"lafan1.bvh", lafanNames(""), "lafan1"},
      {"mixamo.bvh", lafanNames("mixamorig:"), "mixamo"},
      {"mixamo1.bvh", lafanNames("mixamorig1:"), "mixamo"},
      {"namespace.bvh", lafanNames("Character1:"), "lafan1"},  // an exporter's namespace
      {"xsens.bvh", xsens, "xsens-mvn"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const SkeletonMotion m = writeAndRead(c.file, renamedDemo(c.names));
    ASSERT_EQ(m.jointCount(), daz.jointCount());
    EXPECT_EQ(m.joints[1].name, c.names.at("abdomen"));
    const RetargetModel M = makeRetargetModel(m, asimo());
    EXPECT_EQ(M.naming, c.naming);
    EXPECT_EQ(M.joint, makeRetargetModel(daz, asimo()).joint);
    EXPECT_LT(landmarkDifference(retarget(m, asimo()), expected), kExact);
  }
  // The cgspeed MotionBuilder skeleton has no Spine2: still its own table, not LAFAN1's.
  std::map<std::string, std::string> mb = lafanNames("");
  mb["abdomen"] = "Spine", mb["chest"] = "Spine1";
  EXPECT_EQ(makeRetargetModel(writeAndRead("mb.bvh", renamedDemo(mb)), asimo()).naming, "cgspeed-motionbuilder");
}

TEST(RetargetNaming, JointNamesMatch) {
  EXPECT_TRUE(jointHasName("mixamorig:Hips", "mixamorig:Hips"));
  EXPECT_TRUE(jointHasName("mixamorig12:LeftToeBase", "mixamorig:lefttoebase"));
  EXPECT_TRUE(jointHasName("Char:Hips", "Hips"));
  EXPECT_TRUE(jointHasName("HIPS", "Hips"));
  EXPECT_FALSE(jointHasName("mixamorigX:Hips", "mixamorig:Hips"));
  EXPECT_FALSE(jointHasName("Hips", "mixamorig:Hips"));
  EXPECT_FALSE(jointHasName("other:Hips", "mixamorig:Hips"));
  EXPECT_FALSE(jointHasName("Hips2", "Hips"));
  EXPECT_FALSE(jointHasName("a:", "Hips"));
}

TEST(RetargetNaming, SkeletonMapOnARenamedSkeleton) {
  const SkeletonMotion daz = formats::readBvhFile(kDemo);
  // Names no table knows.
  std::map<std::string, std::string> names = {{"hip", "Becken"},           {"chest", "Brust"},   {"head", "Kopf"},
                                              {"rShldr", "SchulterR"},     {"rForeArm", "EllR"}, {"rHand", "HandR"},
                                              {"lShldr", "SchulterL"},     {"lForeArm", "EllL"}, {"lHand", "HandL"},
                                              {"rThigh", "OberschenkelR"}, {"rShin", "KnieR"},   {"rFoot", "FussR"},
                                              {"lThigh", "OberschenkelL"}, {"lShin", "KnieL"},   {"lFoot", "FussL"}};
  const SkeletonMotion m = writeAndRead("renamed.bvh", renamedDemo(names));
  try {
    makeRetargetModel(m, asimo());
    ADD_FAILURE() << "no error";
  } catch (const MocapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no naming table knows this skeleton"), std::string::npos) << what;
    EXPECT_NE(what.find("cmu-asf 0, cgspeed-daz 0, mixamo 0"), std::string::npos) << what;
    EXPECT_NE(what.find("xsens-mvn 0)"), std::string::npos) << what;
    EXPECT_NE(what.find("the skeleton's joints: Becken, abdomen, Brust"), std::string::npos) << what;
    EXPECT_NE(what.find("--skeleton-map"), std::string::npos) << what;
  }
  RetargetOptions o;
  o.skeleton_map.source = "map.json";
  const std::map<std::string, std::string> landmark = {
      {"hip", "pelvis"},       {"chest", "chest"},  {"head", "head"},         {"rShldr", "r_shoulder"},
      {"rForeArm", "r_elbow"}, {"rHand", "r_hand"}, {"lShldr", "l_shoulder"}, {"lForeArm", "l_elbow"},
      {"lHand", "l_hand"},     {"rThigh", "r_hip"}, {"rShin", "r_knee"},      {"rFoot", "r_ankle"},
      {"lThigh", "l_hip"},     {"lShin", "l_knee"}, {"lFoot", "l_ankle"}};
  for (const auto& [daz_name, lm] : landmark)  // a candidate the clip lacks first, then its name
    o.skeleton_map.entries.push_back({lm, {"Missing_" + lm, names.at(daz_name)}, 2});
  const RetargetModel M = makeRetargetModel(m, asimo(), o);
  EXPECT_EQ(M.naming, "skeleton-map");
  EXPECT_EQ(M.joint, makeRetargetModel(daz, asimo()).joint);
  EXPECT_LT(landmarkDifference(retarget(m, asimo(), o), retarget(daz, asimo())), kExact);

  // Partly: the rest from the table.
  RetargetOptions part;
  part.skeleton_map = {"map.json", {{"chest", {"abdomen"}, 3}}};
  EXPECT_EQ(makeRetargetModel(daz, asimo(), part).naming, "cgspeed-daz+skeleton-map");
  EXPECT_EQ(makeRetargetModel(daz, asimo(), part).joint[static_cast<size_t>(L(Landmark::Chest))],
            daz.jointIndex("abdomen"));
  // A robot config's landmark_map gives way to the clip's map.
  Robot r = asimo();
  r.config.landmark_map = {{"chest", "neck"}};
  EXPECT_EQ(makeRetargetModel(daz, r, part).joint[static_cast<size_t>(L(Landmark::Chest))], daz.jointIndex("abdomen"));

  // Errors name the map's file and line.
  auto error = [&](const SkeletonMap& map) -> std::string {
    RetargetOptions bad;
    bad.skeleton_map = map;
    try {
      makeRetargetModel(daz, asimo(), bad);
    } catch (const MocapError& e) {
      EXPECT_EQ(e.file(), "map.json");
      EXPECT_EQ(e.line(), 4);
      return e.what();
    }
    return "no error";
  };
  std::string what = error({"map.json", {{"r_hnd", {"rHand"}, 4}}});
  EXPECT_NE(what.find("'r_hnd' is not a landmark (did you mean r_hand? the landmarks: pelvis, chest"),
            std::string::npos)
      << what;
  what = error({"map.json", {{"r_hand", {"RightHand", "rHnd"}, 4}}});
  EXPECT_NE(what.find("r_hand: none of 'RightHand', 'rHnd' is in the skeleton of " + daz.source), std::string::npos)
      << what;
  EXPECT_NE(what.find("closest joints: rHand"), std::string::npos) << what;
}

TEST(Retarget, ZUpSourceGivesTheSameLandmarks) {
  const SkeletonMotion y = formats::readBvhFile(kDemo);
  // The same clip expressed with z up: the root's rotation and translation turned by Rx(+90°).
  SkeletonMotion z = y;
  const Eigen::Quaterniond A(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
  for (int f = 0; f < z.num_frames; ++f) {
    z.rotation(f, 0) = A * z.rotation(f, 0);
    z.translations[static_cast<size_t>(f) * static_cast<size_t>(z.num_tracks)] = A * z.rootTranslation(f);
  }
  z.units.up = UpAxis::Z;
  const LandmarkMotion a = retarget(y, asimo()), b = retarget(z, asimo());
  double worst = 0;
  for (size_t k = 0; k < a.frames.size(); k += 7)
    for (int l = 0; l < kLandmarkCount; ++l)
      worst =
          std::max(worst, (a.frames[k].p[static_cast<size_t>(l)] - b.frames[k].p[static_cast<size_t>(l)]).norm() +
                              (a.frames[k].R[static_cast<size_t>(l)] - b.frames[k].R[static_cast<size_t>(l)]).norm());
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(makeRetargetModel(y, asimo()).up_origin, "recorded");
  // Recorded as Y up (the BVH default) although it is Z up: detected, same landmarks.
  SkeletonMotion z_as_y = z;
  z_as_y.units.up = UpAxis::Y;
  const RetargetModel M = makeRetargetModel(z_as_y, asimo());
  EXPECT_EQ(M.up, UpAxis::Z);
  EXPECT_EQ(M.up_origin, "detected");
  const LandmarkMotion c = retarget(z_as_y, asimo());
  EXPECT_LT((c.frames[500].p[5] - a.frames[500].p[5]).norm(), 1e-9);
  // Told the wrong up axis, the skeleton is lying down: refused with a hint.
  RetargetOptions o;
  o.up = UpAxis::Y;
  try {
    makeRetargetModel(z, asimo(), o);
    ADD_FAILURE() << "no error";
  } catch (const MocapError& e) {
    EXPECT_NE(std::string(e.what()).find("up axis"), std::string::npos) << e.what();
  }
}

TEST(Retarget, ReferenceFrameOption) {
  const SkeletonMotion m = formats::readBvhFile(kDemo);
  RetargetOptions o;
  o.reference_frame = 600;
  const RetargetModel M = makeRetargetModel(m, asimo(), o);
  RetargetData D(m);
  LandmarkFrame F;
  retargetFrame(M, D, m, 600, F);
  EXPECT_LT((F.p[static_cast<size_t>(L(Landmark::Chest))] - M.robot_standing[static_cast<size_t>(L(Landmark::Chest))].p)
                .norm(),
            kExact);
}

TEST(Retarget, NoAllocationPerFrame) {
  const SkeletonMotion m = formats::readBvhFile(kDemo);
  const RetargetModel M = makeRetargetModel(m, asimo());
  RetargetData D(m);
  LandmarkFrame F;
  retargetFrame(M, D, m, 0, F);
  g_allocations = 0;
  g_counting = true;
  for (int f = 0; f < m.num_frames; f += 10) retargetFrame(M, D, m, f, F);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(RobotConfig, LandmarkMapIsParsedAndChecked) {
  const std::string base = R"({"urdf": "x.urdf", "base_link": "torso",
    "feet": {"right": {"link": "a", "ankle_frame": "a", "sole_frame": "a", "sole_polygon": [], "leg_joints": []},
             "left": {"link": "a", "ankle_frame": "a", "sole_frame": "a", "sole_polygon": [], "leg_joints": []}})";
  const RobotConfig c =
      formats::parseRobotConfig(base + R"(, "landmark_map": {"chest": "upperback", "r_hand": "rhand"}})", "cfg.json");
  ASSERT_EQ(c.landmark_map.size(), 2u);
  EXPECT_EQ(c.landmark_map[0], (std::pair<std::string, std::string>{"chest", "upperback"}));
  try {
    formats::parseRobotConfig(base + R"(, "landmark_map": {"torso": "x"}})", "cfg.json");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("landmark_map.torso"), std::string::npos) << e.what();
  }
  EXPECT_THROW(formats::parseRobotConfig(base + R"(, "landmark_map": {"chest": 3}})", "cfg.json"), ConfigError);
}

}  // namespace
}  // namespace mrac
