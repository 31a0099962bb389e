// No heap allocation per call once Data is built: malloc itself is interposed and counted while the
// algorithms run (Eigen allocates through malloc, operator new does too).
#include <atomic>
#include <cstdlib>
#include <random>

#include "malloc_counter.hpp"
#include "mrac/aba.hpp"
#include "mrac/centroidal.hpp"
#include "mrac/com.hpp"
#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;

TEST(NoAlloc, CounterSeesAllocations) {
  g_allocations = 0;
  g_counting = true;
  VecX* v = new VecX(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);  // the counter is live: new VecX allocates twice
}

TEST(NoAlloc, AlgorithmsDoNotAllocateAfterDataIsBuilt) {
  const Model m = compileModel(test::randomTree(30, 7));
  Data d(m);
  std::mt19937 rng(3);
  const VecX q = randomConfiguration(m, rng), v = test::randomVector(m.nv, rng), a = test::randomVector(m.nv, rng);
  std::vector<Vec6> fext(m.nb, Vec6::Zero());
  fext[5] << 1, 2, 3, 4, 5, 6;
  const int frame = static_cast<int>(m.frames.size()) - 1;
  VecX tau = VecX::Zero(m.nv);
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 10; ++k) {
    forwardKinematics(m, d, q, v, a);
    updateFramePlacements(m, d);
    rnea(m, d, q, v, a);
    rnea(m, d, q, v, a, fext);
    nonLinearEffects(m, d, q, v);
    crba(m, d, q);
    aba(m, d, q, v, tau);
    aba(m, d, q, v, tau, fext);
    baseArticulatedInertia(m, d, q);
    frameJacobian(m, d, frame);
    frameJdotQdot(m, d, q, v, frame);
    centerOfMass(m, d, q);
    comJacobian(m, d, q);
    centroidalMomentum(m, d, q, v);
    centroidalMomentumMatrix(m, d, q);
    computedZmp(m, d, q, v, a);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/robot_loader.hpp"

// The filter step (geometric distribution): no allocation per step, also while modifying.
TEST(NoAlloc, FilterStepDoesNotAllocate) {
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                         {r.model.jointIndex("l_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                         {r.model.jointIndex("waist_yaw"), 0.4, 2 * M_PI * 0.5, 0.3}};
  std::vector<test::ReferenceStep> ref;
  for (int k = 0; k < 800; ++k)
    ref.push_back(test::referenceAt(r, d, waves, Vec3(0.03, 0.02, 0), 2 * M_PI * 0.7, k / 200.0));
  FilterOptions o;
  MracFilter f(r, o);
  f.reset(ref[0].q, ref[0].v);
  f.step(ref[0].q, ref[0].v, ref[0].a);  // first step may size internal buffers
  int modifying = 0;
  g_allocations = 0;
  g_counting = true;
  for (size_t k = 1; k < ref.size(); ++k)
    modifying += f.step(ref[k].q, ref[k].v, ref[k].a).mode == FilterMode::Modifying;
  g_counting = false;
  EXPECT_GT(modifying, 0) << "the run must include modification steps";
  EXPECT_EQ(g_allocations.load(), 0);
}

#include "mrac/kinematics.hpp"

// Stepping (MracFilter::setFeet): a new contact set and moving sole targets every step, the support
// switching between both soles and one: no allocation per step either.
TEST(NoAlloc, FilterStepWithChangingFeetDoesNotAllocate) {
  const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0}};
  std::vector<test::ReferenceStep> ref;
  for (int k = 0; k < 400; ++k)
    ref.push_back(test::referenceAt(r, d, waves, Vec3(0.01, 0.0, 0), 2 * M_PI * 0.7, k / 200.0));
  forwardKinematics(r.model, d, ref[0].q);
  const Pose sole0[2] = {framePlacement(r.model, d, r.feet[0].sole_frame),
                         framePlacement(r.model, d, r.feet[1].sole_frame)};
  FilterOptions o;
  MracFilter f(r, o);
  f.reset(ref[0].q, ref[0].v);
  f.step(ref[0].q, ref[0].v, ref[0].a);
  const double both = f.support().area();
  int single = 0;
  g_allocations = 0;
  g_counting = true;
  for (size_t k = 1; k < ref.size(); ++k) {
    const bool lifted = (k / 50) % 2 == 1;  // the left foot stands, then lifts 1 mm per step, and so on
    const bool stance[2] = {true, !lifted};
    Pose sole[2] = {sole0[0], sole0[1]};
    Vec6 tw[2] = {Vec6::Zero(), Vec6::Zero()}, ac[2] = {Vec6::Zero(), Vec6::Zero()};
    if (lifted) {
      sole[1].p.z() += 0.001 * static_cast<double>(k % 50);
      tw[1](5) = 0.2;
    }
    f.setFeet(stance, sole, tw, ac);
    f.step(ref[k].q, ref[k].v, ref[k].a);
    single += lifted && f.support().area() < 0.6 * both;
  }
  g_counting = false;
  EXPECT_GT(single, 0) << "the run must include single-support steps";
  EXPECT_EQ(g_allocations.load(), 0);
}
