// CCLIK throughput: IK frames (control steps) per second on one core, constraints on.
//
// What is measured:
//   BM_CclikStep/<robot>[_upper_body]   (upper-body mode: plus the CoM balance task) one streaming Cclik::step (torso
//   clamp, leg IK, upper-body QP with joint
//                          limits, velocity and acceleration bounds, self-collision dampers over all
//                          checked capsule pairs), on a reachable synthetic clip resampled to 200 Hz
//   BM_SolveIk/<robot>     the whole batch pipeline per output sample: resampling, the steps above,
//                          B-spline smoothing, legs re-solved with feet-at-rest rates and the
//                          re-evaluated status (clearance, soles, hands)
//   BM_SolveIkAdversarial  the batch pipeline on self-colliding, partly unreachable targets
// Not measured: loading the robot, building the synthetic landmarks.
// items_per_second = IK frames per second per core. Reference point: GMR (Python + mink) reports
// 35–70 fps.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "ik_synthetic.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/ik/cclik.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/pipeline/process.hpp"

using namespace mrac;
using namespace mrac::ik;

namespace {

struct Fixture {
  Robot robot;
  LandmarkMotion motion;
  std::vector<LandmarkFrame> frames;  // at the control rate
  // The same frames as upper-body mode makes them (retarget.hpp): the pelvis back over the feet with
  // its standing pose but the clip's height, every other landmark moved with it (relative to the trunk).
  std::vector<LandmarkFrame> frames_upper_body;
};

const Fixture* fixture(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Fixture>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second.get();
  const std::string dir = std::string(MRAC_MODELS_DIR) + "/" + name;
  if (name != "asimo" && !std::filesystem::is_directory(MRAC_CORPUS_DIR)) return nullptr;
  auto f = std::make_unique<Fixture>();
  f->robot = formats::loadRobot(dir);
  test::SyntheticMotionSpec spec;
  spec.duration = 6.0;
  f->motion = test::collisionFreeMotion(f->robot, spec, 0.03).landmarks;
  const LandmarkInterpolator interp(f->motion, robotLandmarks(f->robot, f->robot.standing_q), 0.0);
  const IkOptions opt;
  for (int k = 1; k <= static_cast<int>(spec.duration * opt.rate); ++k) {
    f->frames.emplace_back();
    interp.at(k / opt.rate, f->frames.back());
  }
  const LandmarkFrame standing = robotLandmarks(f->robot, f->robot.standing_q);
  for (const LandmarkFrame& fr : f->frames) {
    LandmarkFrame u = fr;
    const Pose T(fr.R[0], fr.p[0]);
    const Pose Tu(standing.R[0], Vec3(standing.p[0].x(), standing.p[0].y(), fr.p[0].z()));
    const Pose G = Tu * T.inverse();
    for (int l = 0; l < kLandmarkCount; ++l) {
      const Pose X = G * Pose(fr.R[static_cast<size_t>(l)], fr.p[static_cast<size_t>(l)]);
      u.R[static_cast<size_t>(l)] = X.R;
      u.p[static_cast<size_t>(l)] = X.p;
    }
    f->frames_upper_body.push_back(u);
  }
  return (cache[name] = std::move(f)).get();
}

/// The IK options of a task mode (upper-body: plus the CoM balance task and the calmer torso follower).
IkOptions modeOptions(bool upper_body) {
  return mrac::ikOptionsFor(mrac::PipelineOptions(), upper_body ? TaskMode::UpperBody : TaskMode::WholeBody);
}

void BM_CclikStep(benchmark::State& state, const std::string& name, bool upper_body) {
  const Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("corpus folder not found");
    return;
  }
  Cclik ik(f->robot, modeOptions(upper_body));
  ik.reset(f->robot.standing_q);
  const std::vector<LandmarkFrame>& frames = upper_body ? f->frames_upper_body : f->frames;
  size_t k = 0;
  int not_converged = 0, collision_rows = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ik.step(frames[k]).data());
    not_converged += ik.status().converged ? 0 : 1;
    collision_rows += ik.status().collision_active;
    if (++k == frames.size()) {
      k = 0;
      ik.reset(f->robot.standing_q);
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["not_converged"] = benchmark::Counter(not_converged, benchmark::Counter::kAvgIterations);
  state.counters["capsule_pairs"] = static_cast<double>(f->robot.capsule_pairs.size());
}

void BM_SolveIk(benchmark::State& state, const std::string& name) {
  const Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("corpus folder not found");
    return;
  }
  long samples = 0;
  for (auto _ : state) {
    const JointTrajectory tr = solveIk(f->robot, f->motion, IkOptions());
    samples += tr.size();
    benchmark::DoNotOptimize(tr.q.back().data());
  }
  state.SetItemsProcessed(samples);
}

void BM_SolveIkAdversarial(benchmark::State& state) {
  const Fixture* f = fixture("asimo");
  LandmarkMotion m = f->motion;
  const int RH = static_cast<int>(Landmark::RHand), LH = static_cast<int>(Landmark::LHand),
            PV = static_cast<int>(Landmark::Pelvis);
  for (size_t k = 0; k < m.frames.size(); ++k) {
    const double s = 0.5 * (1 - std::cos(2.0 * k / m.rate));
    m.frames[k].p[RH] = (1 - s) * m.frames[k].p[RH] + s * (m.frames[k].p[PV] + Vec3(0.02, 0.10, -0.05));
    m.frames[k].p[LH] = m.frames[k].p[PV] + Vec3(1.0, 0.4, 0.3);
  }
  long samples = 0;
  for (auto _ : state) {
    const JointTrajectory tr = solveIk(f->robot, m, IkOptions());
    samples += tr.size();
    benchmark::DoNotOptimize(tr.q.back().data());
  }
  state.SetItemsProcessed(samples);
}

}  // namespace

BENCHMARK_CAPTURE(BM_CclikStep, asimo, std::string("asimo"), false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CclikStep, asimo_upper_body, std::string("asimo"), true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CclikStep, talos, std::string("talos"), false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CclikStep, talos_upper_body, std::string("talos"), true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CclikStep, h1, std::string("h1"), false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CclikStep, h1_upper_body, std::string("h1"), true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SolveIk, asimo, std::string("asimo"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SolveIk, talos, std::string("talos"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SolveIk, h1, std::string("h1"))->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SolveIkAdversarial)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
