// MuJoCo 2.2.2 as the independent oracle: the MJCF that formats::writeMjcf writes from the URDF-level
// description is compiled by MuJoCo, and our compiled Model must give the same inverse dynamics,
// mass matrix, centre of mass, link poses and frame Jacobians at random states (kOracleRel), for the bundled robot,
// Unitree H1, PAL TALOS (corpus) and seeded random trees (prismatic, continuous, random axes).
// Conventions and the state / force maps: mujoco_util.hpp.
#include <cmath>
#include <cstdio>
#include <random>

#include "mrac/com.hpp"
#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"
#include "mrac/verify/replay.hpp"
#include "mujoco_util.hpp"
#include "test_util.hpp"

using namespace mrac;
using test::kOracleRel;
using test::relErr;

namespace {

using RowMatX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kOracleStates = 1000;
constexpr int kTreeStates = 100;

// Our model and MuJoCo's, built from the same description.
struct Pair {
  std::string name;
  ModelDescription desc;
  Model model;
  test::MjModelPtr m;
  test::MjDataPtr d;
  test::MjMap map;
  RobotConfig config;  // robots only
  VecX standing_q;  // robots only
};

Pair makePair(const std::string& name, const ModelDescription& desc, const Model& model,
              const formats::MjcfOptions& opt = {}) {
  Pair p;
  p.name = name;
  p.desc = desc;
  p.model = model;
  p.m = test::loadMjcf(formats::writeMjcf(desc, opt));
  p.d.reset(mj_makeData(p.m.get()));
  p.map = test::mapModels(p.model, p.m.get());
  return p;
}

// A robot through its config: ours from formats::loadRobot, MuJoCo's from the configured URDF description.
Pair robotPair(const std::string& dir, const std::string& urdf = "", bool simulation = false) {
  const formats::RobotFiles files = formats::readRobotFiles(dir, urdf);
  formats::MjcfOptions opt;
  if (simulation) {
    opt.joint_limits = true;
    opt.floor = true;
    opt.soles = formats::mjcfSoles(files.config);
  }
  const Robot robot = formats::loadRobot(dir, urdf);
  Pair p = makePair(files.config.name, formats::configuredDescription(files.urdf, files.config), robot.model, opt);
  p.config = files.config;
  p.standing_q = robot.standing_q;
  return p;
}

Pair treePair(int n, unsigned seed) {
  const ModelDescription desc = test::randomTree(n, seed);
  return makePair(desc.name, desc, compileModel(desc));
}

struct OracleErrors {
  double tau = 0, M = 0, com = 0, pose = 0, J = 0;
};

// Runs MuJoCo's position and velocity stages needed by mj_rne / mj_crb at our state (q, v, a).
void mujocoAt(Pair& P, const VecX& q, const VecX& v, const VecX& a) {
  test::setMujocoState(P.model, P.map, P.m.get(), P.d.get(), q, v, a);
  mj_kinematics(P.m.get(), P.d.get());
  mj_comPos(P.m.get(), P.d.get());
  mj_comVel(P.m.get(), P.d.get());
}

OracleErrors oracle(Pair& P, int states, unsigned seed) {
  const Model& model = P.model;
  mjModel* m = P.m.get();
  mjData* d = P.d.get();
  Data data(model);
  std::mt19937 rng(seed);
  std::vector<mjtNum> rne(m->nv), jacp(3 * m->nv), jacr(3 * m->nv);
  OracleErrors e;
  for (int s = 0; s < states; ++s) {
    const VecX q = randomConfiguration(model, rng);
    const VecX v = test::randomVector(model.nv, rng, 2.0);
    const VecX a = test::randomVector(model.nv, rng, 3.0);
    mujocoAt(P, q, v, a);

    mj_rne(m, d, 1, rne.data());
    const VecX tau_mj = test::forceFromMujoco(model, P.map, q, rne.data());
    e.tau = std::max(e.tau, relErr(rnea(model, data, q, v, a), tau_mj));

    mj_crb(m, d);
    const MatX M_mj = test::massMatrixFromMujoco(model, P.map, q, m, d);
    e.M = std::max(e.M, relErr(crba(model, data, q), M_mj));

    const Vec3 com_mj(d->subtree_com + 3 * P.map.root_body);
    e.com = std::max(e.com, relErr(centerOfMass(model, data, q), com_mj));

    forwardKinematics(model, data, q);
    updateFramePlacements(model, data);
    const MatX T = test::velocityMap(model, P.map, q);
    for (size_t f = 0; f < model.frames.size(); ++f) {
      const int b = P.map.body_of_frame[f], site = P.map.site_of_frame[f];
      if (b < 0 && site < 0) {
        ADD_FAILURE() << P.name << ": frame '" << model.frames[f].name << "' is not in the MJCF";
        e.pose = INFINITY;
        continue;
      }
      const Pose X_mj = b >= 0 ? test::mujocoBodyPose(d, b) : test::mujocoSitePose(d, site);
      e.pose = std::max({e.pose, relErr(data.oMf[f].p, X_mj.p), relErr(data.oMf[f].R, X_mj.R)});
      // Frame Jacobian (world-aligned, at the frame origin) vs mj_jac at that point of the body.
      const int jb = b >= 0 ? b : m->site_bodyid[site];
      mj_jac(m, d, jacp.data(), jacr.data(), X_mj.p.data(), jb);
      MatX J_mj(6, m->nv);
      J_mj.topRows(3) = Eigen::Map<const RowMatX>(jacr.data(), 3, m->nv);
      J_mj.bottomRows(3) = Eigen::Map<const RowMatX>(jacp.data(), 3, m->nv);
      e.J = std::max(e.J, relErr(frameJacobian(model, data, static_cast<int>(f)), MatX(J_mj * T)));
    }
  }
  std::printf("[ oracle   ] %-10s %4d states: max rel err  tau %.1e  M %.1e  CoM %.1e  poses %.1e  J %.1e\n",
              P.name.c_str(), states, e.tau, e.M, e.com, e.pose, e.J);
  return e;
}

void expectOracle(Pair P, int states, unsigned seed) {
  const OracleErrors e = oracle(P, states, seed);
  EXPECT_LT(e.tau, kOracleRel) << P.name << ": inverse dynamics (rnea vs mj_rne)";
  EXPECT_LT(e.M, kOracleRel) << P.name << ": mass matrix (crba vs mj_crb)";
  EXPECT_LT(e.com, kOracleRel) << P.name << ": centre of mass (vs subtree_com of the base)";
  EXPECT_LT(e.pose, kOracleRel) << P.name << ": link poses (vs xpos/xquat, site_xpos/site_xmat)";
  EXPECT_LT(e.J, kOracleRel) << P.name << ": frame Jacobians (vs mj_jac)";
}

}  // namespace

TEST(MuJoCoOracle, BundledAsimo) { expectOracle(robotPair(MRAC_MODELS_DIR "/asimo"), kOracleStates, 1); }

TEST(MuJoCoOracle, UnitreeH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  expectOracle(robotPair(MRAC_MODELS_DIR "/h1", corpus + "/robots/unitree_h1/h1.urdf"), kOracleStates, 2);
}

TEST(MuJoCoOracle, PalTalos) {
  MRAC_REQUIRE_CORPUS(corpus);
  expectOracle(robotPair(MRAC_MODELS_DIR "/talos", corpus + "/robots/pal_talos/talos_reduced.urdf"), kOracleStates, 3);
}

// Random axes, prismatic and continuous joints, fixed links in the middle of chains.
TEST(MuJoCoOracle, RandomTrees) {
  for (int t = 0; t < 8; ++t) expectOracle(treePair(5 + 4 * t, 200 + t), kTreeStates, 10 + t);
}

// Links MuJoCo would reject alone, on fixed joints: one breaking the triangle inequality (lumped into
// its parent by the writer), a point mass, a massless link, a chain of two fixed links.
TEST(MuJoCoOracle, AwkwardFixedLinks) {
  ModelDescription desc = test::randomTree(8, 400, /*with_fixed=*/false);
  auto addFixed = [&](const std::string& name, const std::string& parent, double mass, const Vec3& moments) {
    LinkDescription l;
    l.name = name;
    l.has_inertial = mass > 0;
    l.mass = mass;
    l.inertial_origin = Pose(rpyToRot(Vec3(0.3, -0.2, 0.5)), Vec3(0.05, -0.02, 0.1));
    l.inertia = moments.asDiagonal();
    desc.links.push_back(l);
    JointDescription j;
    j.name = name + "_joint";
    j.type = JointType::Fixed;
    j.parent = parent;
    j.child = name;
    j.origin = Pose(rpyToRot(Vec3(-0.4, 0.1, 0.2)), Vec3(0.1, 0.2, -0.1));
    desc.joints.push_back(j);
  };
  const Vec3 bad(0.786e-4, 1.475e-4, 2.319e-4);  // TALOS gripper_*_motor_single_link: A + B < C
  addFixed("bad_triangle", "link3", 0.15, bad);
  addFixed("on_bad_triangle", "bad_triangle", 0.05, bad);
  addFixed("point_mass", "link5", 0.1, Vec3::Zero());
  addFixed("massless", "link7", 0.0, Vec3::Zero());
  Pair P = makePair("awkward", desc, compileModel(desc));
  const mjModel* m = P.m.get();
  EXPECT_EQ(m->body_mass[mj_name2id(m, mjOBJ_BODY, "on_bad_triangle")], 0.0) << "not lumped";
  EXPECT_EQ(m->body_mass[mj_name2id(m, mjOBJ_BODY, "point_mass")], 0.1);
  expectOracle(std::move(P), kTreeStates, 20);
}

// mj_inverse (the full inverse pipeline) agrees with mj_rne: no passive, constraint or actuator
// force interferes with the oracle MJCF.
TEST(MuJoCoOracle, InverseHasNoOtherForces) {
  Pair P = robotPair(MRAC_MODELS_DIR "/asimo");
  std::mt19937 rng(5);
  std::vector<mjtNum> rne(P.m->nv);
  for (int s = 0; s < 20; ++s) {
    const VecX q = randomConfiguration(P.model, rng);
    const VecX v = test::randomVector(P.model.nv, rng, 2.0), a = test::randomVector(P.model.nv, rng, 3.0);
    mujocoAt(P, q, v, a);
    mj_rne(P.m.get(), P.d.get(), 1, rne.data());
    mj_inverse(P.m.get(), P.d.get());
    const Eigen::Map<const VecX> inv(P.d->qfrc_inverse, P.m->nv), ref(rne.data(), P.m->nv);
    EXPECT_LT(relErr(inv, ref), 1e-12);
    EXPECT_EQ(P.d->nefc, 0);
  }
}

// MuJoCo welds the bodies of fixed joints itself: each of our bodies must be exactly one MuJoCo weld
// group, with the same composite spatial inertia, and every link frame on the right body.
TEST(MuJoCoOracle, FixedLinksMergeLikeMuJoCoWelds) {
  std::vector<Pair> pairs;
  pairs.push_back(robotPair(MRAC_MODELS_DIR "/asimo"));
  const std::string corpus = test::corpusDir();
  if (!corpus.empty()) {
    pairs.push_back(robotPair(MRAC_MODELS_DIR "/h1", corpus + "/robots/unitree_h1/h1.urdf"));
    pairs.push_back(robotPair(MRAC_MODELS_DIR "/talos", corpus + "/robots/pal_talos/talos_reduced.urdf"));
  }
  pairs.push_back(treePair(20, 300));
  for (Pair& P : pairs) {
    const Model& model = P.model;
    const mjModel* m = P.m.get();
    mjData* d = P.d.get();
    int moving = 0;
    for (int b = 1; b < m->nbody; ++b) moving += m->body_dofnum[b] > 0;
    EXPECT_EQ(moving, model.nb) << P.name;

    std::mt19937 rng(9);
    Data data(model);
    const VecX q = randomConfiguration(model, rng);
    test::setMujocoState(model, P.map, m, d, q, VecX::Zero(model.nv), VecX::Zero(model.nv));
    mj_kinematics(m, d);
    forwardKinematics(model, data, q);
    double worst = 0;
    for (int i = 0; i < model.nb; ++i) {
      const int bi = mj_name2id(m, mjOBJ_BODY, model.body_name[i].c_str());
      ASSERT_GE(bi, 0) << model.body_name[i];
      EXPECT_EQ(m->body_weldid[bi], bi) << P.name << ": " << model.body_name[i] << " is not a MuJoCo moving body";
      Inertia welded;  // Σ over the weld group, world frame, about the world origin
      for (int b = 1; b < m->nbody; ++b) {
        if (m->body_weldid[b] != bi) continue;
        Mat3 Rb;
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) Rb(r, c) = d->ximat[9 * b + 3 * r + c];
        const Vec3 diag(m->body_inertia + 3 * b);
        welded = welded + Inertia::fromMassComInertia(m->body_mass[b], Vec3(d->xipos + 3 * b),
                                                      Rb * diag.asDiagonal() * Rb.transpose());
      }
      const Inertia in_body = welded.expressedIn(data.oMi[i].inverse());
      worst = std::max(worst, relErr(in_body.matrix(), model.inertia_matrix[i]));
    }
    EXPECT_LT(worst, kOracleRel) << P.name << ": composite inertia of the merged links";
    for (size_t f = 0; f < model.frames.size(); ++f) {
      const int b = P.map.body_of_frame[f];
      if (b < 0) continue;  // an extra frame (a site)
      EXPECT_EQ(std::string(mj_id2name(m, mjOBJ_BODY, m->body_weldid[b])), model.body_name[model.frames[f].body])
          << P.name << ": link '" << model.frames[f].name << "' is on another body";
    }
  }
}

// The MJCF for simulation (issue 6: floor, sole boxes, joint limits) is the same robot: total mass,
// CoM and mass matrix at a few states; the sole boxes sit under the sole frames.
TEST(MjcfWriter, SimulationModelHasTheSameMassProperties) {
  std::vector<Pair> pairs;
  pairs.push_back(robotPair(MRAC_MODELS_DIR "/asimo", "", true));
  const std::string corpus = test::corpusDir();
  if (!corpus.empty()) {
    pairs.push_back(robotPair(MRAC_MODELS_DIR "/h1", corpus + "/robots/unitree_h1/h1.urdf", true));
    pairs.push_back(robotPair(MRAC_MODELS_DIR "/talos", corpus + "/robots/pal_talos/talos_reduced.urdf", true));
  }
  for (Pair& P : pairs) {
    const Model& model = P.model;
    mjModel* m = P.m.get();
    mjData* d = P.d.get();
    EXPECT_NEAR(mj_getTotalmass(m), model.total_mass, kOracleRel * model.total_mass) << P.name;
    EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "floor"), 0);
    EXPECT_EQ(m->opt.disableflags & mjDSBL_CONTACT, 0);
    EXPECT_EQ(m->opt.disableflags & mjDSBL_LIMIT, 0);
    Data data(model);
    std::mt19937 rng(11);
    for (int s = 0; s < 5; ++s) {
      const VecX q = randomConfiguration(model, rng);
      test::setMujocoState(model, P.map, m, d, q, VecX::Zero(model.nv), VecX::Zero(model.nv));
      mj_fwdPosition(m, d);
      EXPECT_LT(relErr(centerOfMass(model, data, q), Vec3(d->subtree_com + 3 * P.map.root_body)), kOracleRel);
      EXPECT_LT(relErr(crba(model, data, q), test::massMatrixFromMujoco(model, P.map, q, m, d)), kOracleRel);
    }
    // Standing posture: each sole corner sphere touches the sole plane z = 0 at its polygon vertex.
    test::setMujocoState(model, P.map, m, d, P.standing_q, VecX::Zero(model.nv), VecX::Zero(model.nv));
    mj_kinematics(m, d);
    forwardKinematics(model, data, P.standing_q);
    for (const auto& foot : P.config.feet) {
      const Pose X_WS = framePlacement(model, data, model.frameId(foot.sole_frame));
      EXPECT_NEAR(X_WS.p.z(), 0.0, 1e-9) << P.name << " " << foot.sole_frame;
      for (size_t k = 0; k < foot.sole_polygon.size(); ++k) {
        const int g = mj_name2id(m, mjOBJ_GEOM, verify::soleCornerGeom(foot.sole_frame, static_cast<int>(k)).c_str());
        ASSERT_GE(g, 0) << foot.sole_frame << " corner " << k;
        ASSERT_EQ(m->geom_type[g], mjGEOM_SPHERE);
        const Vec3 lowest = Vec3(d->geom_xpos + 3 * g) - Vec3(0, 0, m->geom_size[3 * g]);
        const Vec3 vertex = X_WS.act(Vec3(foot.sole_polygon[k].x(), foot.sole_polygon[k].y(), 0.0));
        EXPECT_LT((lowest - vertex).norm(), 1e-9) << P.name << " " << foot.sole_frame << " corner " << k;
      }
    }
  }
}

TEST(MjcfWriter, WritesTheOracleOptions) {
  const formats::RobotFiles files = formats::readRobotFiles(MRAC_MODELS_DIR "/asimo");
  const std::string xml = formats::writeMjcf(formats::configuredDescription(files.urdf, files.config));
  for (const char* s :
       {"inertiafromgeom=\"false\"", "angle=\"radian\"", "armature=\"0\"", "damping=\"0\"", "frictionloss=\"0\"",
        "limited=\"false\"", "gravity=\"0 0 -9.81\"", "<freejoint name=\"root\"/>"})
    EXPECT_NE(xml.find(s), std::string::npos) << s;
  EXPECT_EQ(xml.find("range="), std::string::npos);
  EXPECT_EQ(xml.find("<geom name="), std::string::npos);
}

TEST(MjcfWriter, RejectsBadDescriptions) {
  ModelDescription d = test::randomTree(4, 1);
  d.root = "nope";
  try {
    formats::writeMjcf(d);
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("base link 'nope' does not exist"), std::string::npos) << e.what();
  }
  d.root.clear();
  formats::MjcfOptions opt;
  opt.soles.push_back({"no_such_frame", {{0, 0}, {1, 0}, {0, 1}}});
  EXPECT_THROW(formats::writeMjcf(d, opt), ModelError);

  // A massless link on a moving joint whose child moves on its own: compileModel accepts it (its
  // subtree has mass), MuJoCo does not; the writer says so.
  ModelDescription chain = test::randomTree(3, 2, /*with_fixed=*/false);
  chain.joints[1].parent = "link1";
  chain.links[1].has_inertial = false;
  EXPECT_NO_THROW(compileModel(chain));
  try {
    formats::writeMjcf(chain);
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'link1' moves on joint 'joint1'"), std::string::npos) << e.what();
  }
}
