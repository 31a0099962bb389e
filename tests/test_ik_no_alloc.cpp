// Cclik::step allocates nothing once constructed: malloc is interposed and counted while it runs
// (same technique as test_no_alloc.cpp; a separate executable because the interposition is global).
#include <atomic>
#include <cstdlib>

#include "ik_synthetic.hpp"
#include "malloc_counter.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/cclik.hpp"
#include "test_util.hpp"

using namespace mrac;
using namespace mrac::ik;

namespace {
// Steps through a motion that exercises every branch: tracking, self-collision rows, joint-limit
// dampers, torso clamps (crouch and jump), unreachable hands.
long allocationsDuringSteps(const Robot& robot) {
  test::SyntheticMotionSpec spec;
  spec.duration = 3.0;
  LandmarkMotion m = test::syntheticMotion(robot, spec).landmarks;
  const int RH = static_cast<int>(Landmark::RHand), PV = static_cast<int>(Landmark::Pelvis);
  for (size_t k = 0; k < m.frames.size(); ++k) {
    const double t = k / m.rate;
    if (t > 1.0) m.frames[k].p[RH] = m.frames[k].p[PV] + Vec3(0.02, 0.10, -0.05);  // through the body
    if (t > 2.0) m.frames[k].p[RH] = m.frames[k].p[PV] + Vec3(1.5, 0.0, 0.0);  // out of reach
    for (int l = 0; l < kLandmarkCount; ++l) m.frames[k].p[l].z() += 0.3 * std::sin(3 * t);  // crouch / jump
  }
  const LandmarkInterpolator interp(m, robotLandmarks(robot, robot.standing_q), 0.0);
  std::vector<LandmarkFrame> frames(600);
  for (int k = 0; k < 600; ++k) interp.at((k + 1) / 200.0, frames[k]);
  Cclik ik(robot, IkOptions());
  ik.reset(robot.standing_q);
  ik.step(frames[0]);  // (the first step allocates nothing either, but warm up anyway)
  g_allocations = 0;
  g_counting = true;
  int collisions = 0, clamped = 0;
  for (const LandmarkFrame& f : frames) {
    ik.step(f);
    collisions += ik.status().collision_active;
    clamped += ik.status().torso_height_limited;
  }
  ik.reset(robot.standing_q);
  g_counting = false;
  EXPECT_GT(collisions, 0);
  EXPECT_GT(clamped, 0);
  return g_allocations.load();
}
}  // namespace

TEST(IkNoAlloc, CounterSeesAllocations) {
  g_allocations = 0;
  g_counting = true;
  VecX* v = new VecX(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(IkNoAlloc, CclikStepDoesNotAllocateAsimo) {
  EXPECT_EQ(allocationsDuringSteps(formats::loadRobot(MRAC_MODELS_DIR "/asimo")), 0);
}

TEST(IkNoAlloc, CclikStepDoesNotAllocateH1) {
  MRAC_REQUIRE_CORPUS(corpus);
  EXPECT_EQ(allocationsDuringSteps(formats::loadRobot(MRAC_MODELS_DIR "/h1")), 0);  // 5-DoF legs path
}
