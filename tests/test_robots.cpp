// The bundled robot and the corpus robots (Unitree H1, PAL TALOS) load, with their configs.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "mrac/com.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "mrac/ik/collision_constraint.hpp"
#include "mrac/ik/ik_settings.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;

TEST(Robots, CorpusUrdfsCompile) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Model h1 = compileModel(formats::readUrdf(corpus + "/robots/unitree_h1/h1.urdf"));
  EXPECT_EQ(h1.nj, 19);
  EXPECT_NEAR(h1.total_mass, 59.3, 0.1);
  EXPECT_EQ(h1.body_name[0], "pelvis");
  const Model talos = compileModel(formats::readUrdf(corpus + "/robots/pal_talos/talos_reduced.urdf"));
  EXPECT_EQ(talos.nj, 32);
  EXPECT_NEAR(talos.total_mass, 90.3, 0.1);
  // Every URDF link is a frame.
  EXPECT_GE(talos.frames.size(), 60u);
}

namespace {
void checkStanding(const Robot& r) {
  const Model& m = r.model;
  Data d(m);
  forwardKinematics(m, d, r.standing_q);
  for (int s = 0; s < 2; ++s) {
    const Pose sole = framePlacement(m, d, r.feet[s].sole_frame);
    EXPECT_NEAR(sole.p.z(), 0.0, 1e-9) << r.config.name << " sole " << s;
    EXPECT_NEAR(sole.R.col(2).z(), 1.0, 1e-9) << r.config.name << " sole " << s << " is not flat";
  }
  // Standing still: the computed ZMP is the CoM projection and lies between the feet.
  const VecX zero = VecX::Zero(m.nv);
  const ZmpResult z = computedZmp(m, d, r.standing_q, zero, zero);
  const Vec3 com = centerOfMass(m, d, r.standing_q);
  ASSERT_TRUE(z.supported);
  EXPECT_NEAR(z.p.x(), com.x(), 1e-12);
  EXPECT_NEAR(z.p.y(), com.y(), 1e-12);
  EXPECT_LT(std::abs(com.x()), 0.05) << r.config.name;
  EXPECT_LT(std::abs(com.y()), 0.02) << r.config.name;
  for (const auto& [landmark, id] : r.task_frames) EXPECT_GE(id, 0) << landmark;
}
}  // namespace

TEST(Robots, BundledAsimo) {
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const Model& m = r.model;
  EXPECT_EQ(m.nj, 34);
  EXPECT_NEAR(m.total_mass, 54.0, 1e-9);
  EXPECT_EQ(m.body_name[0], "torso");
  for (int s = 0; s < 2; ++s) EXPECT_EQ(r.feet[s].leg_joints.size(), 6u);
  for (const char* t :
       {"pelvis", "chest", "head", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand"})
    EXPECT_GE(r.taskFrame(t), 0) << t;
  // Every joint has position, velocity and torque limits.
  for (int j = 0; j < m.nj; ++j) {
    EXPECT_TRUE(m.bounded[j]) << m.joint_name[j + 1];
    EXPECT_TRUE(std::isfinite(m.velocity_limit[j])) << m.joint_name[j + 1];
    EXPECT_TRUE(std::isfinite(m.effort_limit[j])) << m.joint_name[j + 1];
  }
  checkStanding(r);
  // Standing height: about 1.30 m for an ASIMO-class robot.
  Data d(m);
  forwardKinematics(m, d, r.standing_q);
  EXPECT_NEAR(framePlacement(m, d, m.frameId("head_frame")).p.z(), 1.2, 0.15);
}

TEST(Robots, UnitreeH1WithConfig) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/h1", corpus + "/robots/unitree_h1/h1.urdf");
  EXPECT_EQ(r.model.nj, 19);
  for (int s = 0; s < 2; ++s) EXPECT_EQ(r.feet[s].leg_joints.size(), 5u);
  checkStanding(r);
}

TEST(Robots, PalTalosWithConfig) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/talos", corpus + "/robots/pal_talos/talos_reduced.urdf");
  EXPECT_EQ(r.model.nj, 32);
  for (int s = 0; s < 2; ++s) EXPECT_EQ(r.feet[s].leg_joints.size(), 6u);
  checkStanding(r);
}

// Unitree G1 (29 DoF): the config's soles from MuJoCo Menagerie's foot spheres (4 per foot, 5 mm, 3 cm
// below the ankle roll link), the standing posture with bent knees, the capsules clear of each other.
TEST(Robots, UnitreeG1WithConfig) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/g1", corpus + "/robots/unitree_g1/g1_29dof.urdf");
  EXPECT_EQ(r.model.nj, 29);
  EXPECT_NEAR(r.model.total_mass, 35.1, 0.1);
  for (int s = 0; s < 2; ++s) EXPECT_EQ(r.feet[s].leg_joints.size(), 6u);
  checkStanding(r);
  Data d(r.model);
  forwardKinematics(r.model, d, r.standing_q);
  for (size_t p = 0; p < r.capsule_pairs.size(); ++p) {
    const ik::CapsuleDistance c = ik::capsulePairClearance(r, d, static_cast<int>(p));
    EXPECT_GT(c.clearance, 0.01) << "capsules " << r.capsule_pairs[p].first << " and " << r.capsule_pairs[p].second;
  }
}

// Unitree G1, 23 DoF (1-DoF waist, 5-DoF arms): the 29-DoF config with its hand frames moved to the
// hand link at the wrist roll joint (the 29-DoF chain's wrist pitch, yaw and palm offsets summed): in
// the standing posture (zero wrists) the hands are where the 29-DoF robot's are.
TEST(Robots, UnitreeG1_23DofWithConfig) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot r = formats::loadRobot("g1_23dof");
  const Robot g = formats::loadRobot("g1");
  EXPECT_EQ(r.model.nj, 23);
  EXPECT_NEAR(r.model.total_mass, 34.1, 0.1);
  for (int s = 0; s < 2; ++s) EXPECT_EQ(r.feet[s].leg_joints.size(), 6u);
  checkStanding(r);
  Data d(r.model), dg(g.model);
  forwardKinematics(r.model, d, r.standing_q);
  forwardKinematics(g.model, dg, g.standing_q);
  for (const char* hand : {"right_hand", "left_hand"}) {
    const Vec3 a = framePlacement(r.model, d, r.model.frameId(hand)).p,
               b = framePlacement(g.model, dg, g.model.frameId(hand)).p;
    EXPECT_LT((a - b).norm(), 0.005) << hand << " " << a.transpose() << " vs " << b.transpose();
  }
  for (size_t p = 0; p < r.capsule_pairs.size(); ++p) {
    const ik::CapsuleDistance c = ik::capsulePairClearance(r, d, static_cast<int>(p));
    EXPECT_GT(c.clearance, 0.01) << "capsules " << r.capsule_pairs[p].first << " and " << r.capsule_pairs[p].second;
  }
}

// --- Robots by name, package:// URDFs (formats/robot_loader.hpp, docs/robot-config.md) --------------

namespace {
// Sets an environment variable for the scope of a test (restored after).
struct ScopedEnv {
  std::string name;
  bool had = false;
  std::string old;
  ScopedEnv(const char* n, const std::string& value) : name(n) {
    if (const char* v = std::getenv(n)) had = true, old = v;
    ::setenv(n, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had)
      ::setenv(name.c_str(), old.c_str(), 1);
    else
      ::unsetenv(name.c_str());
  }
};
std::string thrown(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Robots, ByName) {
  namespace fs = std::filesystem;
  // The bundled robots by name, whatever the current folder.
  const fs::path here = fs::current_path();
  fs::current_path(fs::temp_directory_path());
  EXPECT_EQ(formats::robotConfigPath("asimo"),
            fs::path(MRAC_MODELS_DIR "/asimo/asimo.json").lexically_normal().string());
  EXPECT_EQ(formats::loadRobot("asimo").model.nj, formats::loadRobot(MRAC_MODELS_DIR "/asimo").model.nj);
  std::vector<std::string> names;
  for (const formats::NamedRobot& r : formats::namedRobots()) names.push_back(r.name);
  for (const char* n : {"asimo", "g1", "g1_23dof", "h1", "talos"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // An unknown name lists the known ones; a path-like argument stays a path (its own "cannot read").
  const std::string e = thrown([] { formats::robotConfigPath("asimoo"); });
  EXPECT_NE(e.find("no robot named 'asimoo'"), std::string::npos) << e;
  EXPECT_NE(e.find("asimo, g1, g1_23dof, h1, talos"), std::string::npos) << e;
  EXPECT_EQ(formats::robotConfigPath("./asimoo"), "./asimoo");
  EXPECT_EQ(formats::robotConfigPath("asimoo.json"), "asimoo.json");
  // MRAC_MODELS_PATH comes first: a folder of its own shadows a bundled name.
  const fs::path mine = fs::temp_directory_path() / ("mrac_models_" + std::to_string(::getpid()));
  fs::create_directories(mine / "asimo");
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.json", mine / "asimo" / "asimo.json",
                fs::copy_options::overwrite_existing);
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.urdf", mine / "asimo" / "asimo.urdf",
                fs::copy_options::overwrite_existing);
  {
    ScopedEnv env("MRAC_MODELS_PATH", mine.string() + ":/nonexistent");
    EXPECT_EQ(formats::robotConfigPath("asimo"), (mine / "asimo" / "asimo.json").string());
    EXPECT_EQ(formats::robotModelDirs().front(), mine.string());
  }
  fs::remove_all(mine);
  fs::current_path(here);
}

// mrac's own models/ and data/ (formats/share_dir.hpp): from a build tree the source tree's; MRAC_SHARE_DIR
// replaces it for the default robot and the robots by name. (Installed: tests/install_check.sh.)
TEST(Robots, TheShareFolderAndItsOverride) {
  namespace fs = std::filesystem;
  ASSERT_EQ(std::getenv("MRAC_SHARE_DIR"), nullptr) << "the test expects MRAC_SHARE_DIR unset";
  EXPECT_EQ(formats::shareDir(), MRAC_SOURCE_DIR);
  EXPECT_EQ(formats::defaultRobot(), MRAC_MODELS_DIR "/asimo");
  const fs::path share = fs::temp_directory_path() / ("mrac_share_" + std::to_string(::getpid()));
  fs::create_directories(share / "models" / "mine");
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.json", share / "models" / "mine" / "mine.json",
                fs::copy_options::overwrite_existing);
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.urdf", share / "models" / "mine" / "asimo.urdf",
                fs::copy_options::overwrite_existing);
  {
    ScopedEnv env("MRAC_SHARE_DIR", share.string() + "/");
    EXPECT_EQ(formats::shareDir(), share.string() + "/");  // as given, lexically normal
    EXPECT_EQ(formats::defaultRobot(), (share / "models" / "asimo").string());
    EXPECT_EQ(formats::robotModelDirs().back(), (share / "models").string());
    EXPECT_EQ(formats::robotConfigPath("mine"), (share / "models" / "mine" / "mine.json").string());
    const std::string e = thrown([] { formats::robotConfigPath("talos"); });  // not in this share folder
    EXPECT_NE(e.find("models folders " + (share / "models").string()), std::string::npos) << e;
  }
  EXPECT_EQ(formats::shareDir(), MRAC_SOURCE_DIR);
  fs::remove_all(share);
}

TEST(Robots, PackageUrdfsAreFoundOnTheDescriptionPath) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("mrac_pkg_" + std::to_string(::getpid()));
  fs::create_directories(root / "descriptions" / "my_robot");
  fs::create_directories(root / "config");
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.urdf", root / "descriptions" / "my_robot" / "robot.urdf",
                fs::copy_options::overwrite_existing);
  std::string cfg = formats::readRobotFiles(MRAC_MODELS_DIR "/asimo").config.source;
  std::ifstream in(cfg);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "\"urdf\": \"asimo.urdf\"";
  ASSERT_NE(text.find(from), std::string::npos);
  const std::string config = (root / "config" / "my.json").string();
  auto write = [&](const std::string& urdf_line) {
    std::string t = text;
    t.replace(t.find(from), from.size(), urdf_line);
    std::ofstream(config) << t;
  };
  write("\"urdf\": \"package://my_robot/robot.urdf\", \"urdf_source\": \"https://example.org/my_robot\"");
  {
    ScopedEnv env("MRAC_ROBOT_PATH", "/nonexistent:" + (root / "descriptions").string());
    EXPECT_EQ(formats::loadRobot(config).model.nj, formats::loadRobot(MRAC_MODELS_DIR "/asimo").model.nj);
    EXPECT_EQ(formats::resolveUrdf(formats::readRobotFiles(config).config),
              (root / "descriptions/my_robot/robot.urdf").string());
  }
  {
    ScopedEnv env("MRAC_ROBOT_PATH", "/nonexistent");
    const std::string e = thrown([&] { formats::loadRobot(config); });
    EXPECT_NE(
        e.find(config + ": urdf: package://my_robot/robot.urdf is not in the robot description path (/nonexistent"),
        std::string::npos)
        << e;
    EXPECT_NE(e.find("get it from https://example.org/my_robot"), std::string::npos) << e;
    EXPECT_NE(e.find("MRAC_ROBOT_PATH"), std::string::npos) << e;
    EXPECT_NE(e.find("--urdf"), std::string::npos) << e;
    // --urdf still wins.
    EXPECT_NO_THROW(formats::loadRobot(config, (root / "descriptions/my_robot/robot.urdf").string()));
  }
  for (const char* bad : {"package://", "package://my_robot", "package://my_robot/", "package:///robot.urdf"}) {
    write(std::string("\"urdf\": \"") + bad + "\"");
    const std::string e = thrown([&] { formats::loadRobot(config); });
    EXPECT_NE(e.find("is not package://PACKAGE/PATH"), std::string::npos) << bad << ": " << e;
  }
  fs::remove_all(root);
}

// The bundled H1, TALOS and G1 configs name their URDFs as packages of the corpus folder (the default
// description path of a checkout beside ../shared).
TEST(Robots, CorpusRobotsByName) {
  MRAC_REQUIRE_CORPUS(corpus);
  EXPECT_EQ(formats::loadRobot("h1").model.nj, 19);
  EXPECT_EQ(formats::loadRobot("talos").model.nj, 32);
  EXPECT_EQ(formats::loadRobot("g1").model.nj, 29);
  EXPECT_EQ(formats::loadRobot("g1_23dof").model.nj, 23);
}

// Issue 14 item 3: the IK's bounds and task weights in the config ("ik"): a config without it gives the
// defaults; max_acceleration 40 rad/s^2 (of 80) bounds the upper body's accelerations of the demo clip
// at 40 where the default lets them reach 80 (at 10 the bound gives way to safety in 36 steps, cclik's
// acceleration_relaxed: 27 rad/s^2); bad settings refused naming the file, the line, the key and what
// is expected.
TEST(Robots, IkSettingsInTheConfig) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mrac_ik_settings_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "asimo_ik");
  fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.urdf", dir / "asimo_ik" / "asimo.urdf");
  std::string config;
  {
    std::ifstream in(MRAC_MODELS_DIR "/asimo/asimo.json");
    config.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t close = config.rfind('}');
  auto withIk = [&](const std::string& ik) {
    const fs::path p = dir / "asimo_ik" / "asimo_ik.json";
    std::ofstream(p) << config.substr(0, close) << ",\n  \"ik\": " << ik << "\n}\n";
    return p.string();
  };
  const Robot def = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  EXPECT_TRUE(def.config.ik_settings.empty());
  const Robot set =
      formats::loadRobot(withIk("{\"max_acceleration\": 40, \"hand_orientation_weight\": 0.5, \"knee_margin\": 0.2}"));
  const PipelineOptions o;
  for (TaskMode mode : {TaskMode::WholeBody, TaskMode::UpperBody}) {
    const ik::IkOptions a = ikOptionsFor(def, o, mode), b = ikOptionsFor(set, o, mode), c = ikOptionsFor(o, mode);
    for (const ik::IkSetting& k : ik::ikSettings()) {  // without "ik": the options of before
      ik::IkOptions x = a, y = c;
      EXPECT_EQ(k.field(x), k.field(y)) << k.key;
    }
    EXPECT_EQ(a.max_acceleration, 80.0);
    EXPECT_EQ(b.max_acceleration, 40.0);
    EXPECT_EQ(b.hand.orientation, 0.5);
    EXPECT_EQ(b.hand.position, a.hand.position);
    EXPECT_EQ(b.torso.knee_margin, 0.2);
    EXPECT_EQ(b.torso.max_tilt, a.torso.max_tilt);
  }
  // The IK of the demo clip with each: the upper body's largest |q''| (the smoothed output keeps the
  // raw steps' bound, docs/ik.md) at most 40 rad/s^2 with the setting, above it without.
  const SkeletonMotion clip = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh");
  auto upperBodyPeak = [&](const Robot& r, int* relaxed) {
    LandmarkMotion lm = retarget(clip, r);
    const ik::JointTrajectory tr = ik::solveIk(r, lm, ikOptionsFor(r, o, lm.tasks));
    std::vector<char> leg(r.model.nj, 0);
    for (int side = 0; side < 2; ++side)
      for (int j : r.feet[side].leg_joints) leg[j] = 1;
    double peak = 0;
    *relaxed = 0;
    for (const ik::IkFrameStatus& st : tr.status) *relaxed += st.acceleration_relaxed ? 1 : 0;
    for (int k = 0; k < tr.size(); ++k)
      for (int j = 0; j < r.model.nj; ++j)
        if (!leg[j]) peak = std::max(peak, std::abs(tr.a[k](6 + j)));
    return peak;
  };
  int relaxed_def = 0, relaxed_set = 0;
  const double peak_def = upperBodyPeak(def, &relaxed_def), peak_set = upperBodyPeak(set, &relaxed_set);
  std::printf(
      "demo clip, upper body: max |q''| %.2f rad/s^2 by default (80), %.2f with ik.max_acceleration 40 "
      "(relaxed in %d and %d steps)\n",
      peak_def, peak_set, relaxed_def, relaxed_set);
  EXPECT_GT(peak_def, 40.0 * 1.2);
  EXPECT_EQ(relaxed_set, 0);
  EXPECT_LE(peak_set, 40.0 * (1 + 1e-6));
  // Refused: the file, the line, the key and what is expected.
  auto refused = [&](const std::string& ik, const std::vector<std::string>& said) {
    const std::string p = withIk(ik);
    try {
      formats::loadRobot(p);
      ADD_FAILURE() << "accepted: " << ik;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(p), std::string::npos) << m;
      for (const std::string& w : said) EXPECT_NE(m.find(w), std::string::npos) << w << " not in: " << m;
    }
  };
  const std::string line = "line " + std::to_string(std::count(config.begin(), config.begin() + close, '\n') + 2);
  refused("{\"max_acceleraton\": 10}", {line, "ik.max_acceleraton: unknown key", "did you mean 'max_acceleration'"});
  refused("{\"max_acceleration\": -1}", {line, "ik.max_acceleration", "expected a number in (0, 10000] rad/s^2"});
  refused("{\"max_acceleration\": \"fast\"}", {"ik.max_acceleration", "expected a number", "got string"});
  refused("{\"velocity_scale\": 1.5}", {"ik.velocity_scale", "(0, 1]"});
  refused("{\"collision_influence\": 0.05}", {"ik.collision_influence", "(0.09, 1]"});
  refused("[1, 2]", {"ik", "expected an object of IK settings"});
  fs::remove_all(dir);
}
