// The bundled robot and the corpus robots (Unitree H1, PAL TALOS) load, with their configs.
#include <filesystem>

#include "mrac/com.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/zmp.hpp"
#include "mrac/ik/collision_constraint.hpp"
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
  for (const char* t : {"pelvis", "chest", "head", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand"})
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
