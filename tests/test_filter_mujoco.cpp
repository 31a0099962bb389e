// Independent check of the filter output: recompute the ZMP from the output (q, q̇, q̈) with MuJoCo's
// inverse dynamics (mj_rne on the MJCF written from the URDF description, not our RNEA) and confirm
// it is inside the support on every step.
#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mujoco_util.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {
// The bundled robot in MuJoCo (MJCF written from its URDF description) and the ZMP of a motion
// computed from MuJoCo's inverse dynamics (mj_rne), not from our RNEA.
struct MujocoZmp {
  Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  test::MjModelPtr mm;
  test::MjDataPtr md;
  test::MjMap map;
  std::vector<mjtNum> rne;
  MujocoZmp() {
    const formats::RobotFiles files = formats::readRobotFiles(MRAC_MODELS_DIR "/asimo", "");
    mm = test::loadMjcf(formats::writeMjcf(formats::configuredDescription(files.urdf, files.config)));
    md.reset(mj_makeData(mm.get()));
    map = test::mapModels(r.model, mm.get());
    rne.resize(mm->nv);
  }
  ZmpResult at(const VecX& q, const VecX& v, const VecX& a) {
    test::setMujocoState(r.model, map, mm.get(), md.get(), q, v, a);
    mj_kinematics(mm.get(), md.get());
    mj_comPos(mm.get(), md.get());
    mj_comVel(mm.get(), md.get());
    mj_rne(mm.get(), md.get(), 1, rne.data());
    // MuJoCo's free-joint generalised force: linear part in world coordinates at the base origin,
    // angular part in base coordinates. The net ground wrench about the world origin:
    const VecX tau = test::forceFromMujoco(r.model, map, q, rne.data());
    const Pose X = basePose(q);
    const Vec3 force = X.R * tau.segment<3>(3);
    Vec6 f_net;
    f_net << X.R * tau.head<3>() + X.p.cross(force), force;
    return zmpOfWrench(f_net);
  }
};
}  // namespace

TEST(FilterMujoco, OutputZmpFromMujocoInverseDynamicsIsInsideTheSupport) {
  MujocoZmp mj;
  const Robot& r = mj.r;

  Data d(r.model);
  const double speed = 1.0;
  const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("l_shoulder_pitch"), 0.7, 2 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("waist_yaw"), 0.4, 2 * M_PI * 0.5 * speed, 0.3}};
  const Vec3 amp(0.03, 0.02, 0.0);
  FilterOptions o;
  MracFilter f(r, o);
  const auto s0 = test::referenceAt(r, d, waves, amp, 2 * M_PI * 0.7 * speed, 0.0);
  f.reset(s0.q, s0.v);
  int modified = 0, reference_outside = 0;
  double worst = -INFINITY, worst_true_support = -INFINITY, max_diff = 0;
  for (double t = 0; t < 4.0; t += o.dt) {
    const auto s = test::referenceAt(r, d, waves, amp, 2 * M_PI * 0.7 * speed, t);
    const FilterStep& st = f.step(s.q, s.v, s.a);
    modified += st.mode == FilterMode::Modifying;
    reference_outside += st.reference_distance > 0;
    const ZmpResult z = mj.at(st.q, st.v, st.a);
    ASSERT_TRUE(z.supported);
    max_diff = std::max(max_diff, (z.p - st.zmp_output.p).norm());
    worst = std::max(worst, st.support_shrunk.signedDistance(z.p.head<2>()));
    worst_true_support = std::max(worst_true_support, st.support.signedDistance(z.p.head<2>()));
  }
  EXPECT_GT(reference_outside, 0) << "the reference must leave the support for the test to mean anything";
  EXPECT_GT(modified, 0);
  EXPECT_LT(worst_true_support, -0.01) << "MuJoCo's ZMP of the output stays inside the feet's support";
  EXPECT_LT(worst, 1e-6) << "and inside the support shrunk by the safety margin";
  EXPECT_LT(max_diff, 1e-9) << "MuJoCo and mrac agree on the output ZMP";
}

#include "mrac/formats/clip_reader.hpp"
#include "mrac/pipeline/process.hpp"

// The same check on a real clip through the whole pipeline, played 1.5x faster so that the filter
// has to modify the motion (raise both hands: its reference leaves the support at 1.5x).
TEST(FilterMujoco, RealClipOutputZmpFromMujocoIsInsideTheSupport) {
  MRAC_REQUIRE_CORPUS(corpus);
  MujocoZmp mj;
  const Robot& r = mj.r;
  PipelineOptions o;
  o.speed = 1.5;
  const ClipOutput out =
      processMotion(r, formats::readClip(corpus + "/mocap/bandai/dataset-2_raise-up-both-hands_normal_001.bvh"), o);
  ASSERT_FALSE(out.report.lost);
  const ClipResult& res = out.result;
  double worst = -INFINITY;
  int modified = 0;
  for (int i = 0; i < res.steps(); ++i) {
    VecX q(r.model.nq), v(r.model.nv), a(r.model.nv);
    for (int c = 0; c < r.model.nq; ++c) q(c) = res.q(i, c);
    for (int c = 0; c < r.model.nv; ++c) v(c) = res.v(i, c), a(c) = res.a(i, c);
    modified += res.mode(i, 0) == static_cast<double>(FilterMode::Modifying);
    const ZmpResult z = mj.at(q, v, a);
    ASSERT_TRUE(z.supported);
    Vec2 pts[kMaxSupportVertices];
    const int n = static_cast<int>(res.support_shrunk_count(i, 0));
    for (int k = 0; k < n; ++k) pts[k] = Vec2(res.support_shrunk(i, 2 * k), res.support_shrunk(i, 2 * k + 1));
    worst = std::max(worst, ConvexPolygon::hull(pts, n).signedDistance(z.p.head<2>()));
  }
  EXPECT_GT(modified, 0);
  EXPECT_LT(worst, 1e-6) << "MuJoCo's ZMP of the output leaves the shrunk support";
}
