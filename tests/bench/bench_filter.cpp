// MRAC filter throughput: steps per second per core on the bundled robot, over a reference whose ZMP
// leaves the support (so modification, synchronisation and tracking steps are all measured), with the
// geometric distribution, with the yaw limit (the CLI's default --yaw-limit on: friction 0.7), and with
// Ipopt forced on every step.
#include <benchmark/benchmark.h>

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/optimise/foot_zmp_solver.hpp"

using namespace mrac;

// As the `mrac` CLI does (tool/main.cpp): Ipopt's linear solver is the program's choice.
static const bool kDenseMa27 = mrac::optimise::registerDenseMa27();

namespace {
struct Clip {
  Robot robot;
  std::vector<test::ReferenceStep> ref;
};
const Clip& clip() {
  static const Clip c = [] {
    Clip k{formats::loadRobot(MRAC_MODELS_DIR "/asimo"), {}};
    const Robot& r = k.robot;
    Data d(r.model);
    const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                           {r.model.jointIndex("l_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                           {r.model.jointIndex("waist_yaw"), 0.4, 2 * M_PI * 0.5, 0.3}};
    for (int i = 0; i < 800; ++i)
      k.ref.push_back(test::referenceAt(r, d, waves, Vec3(0.03, 0.02, 0.0), 2 * M_PI * 0.7, i / 200.0));
    return k;
  }();
  return c;
}

void runFilter(benchmark::State& state, DistributionMode dm, double friction = 0.0) {
  const Clip& c = clip();
  FilterOptions o;
  o.distribution = dm;
  o.friction = friction;
  MracFilter f(c.robot, o);
  int modifying = 0, yaw_limited = 0, yaw_assigned = 0;
  for (auto _ : state) {
    f.reset(c.ref[0].q, c.ref[0].v);
    for (const auto& s : c.ref) {
      const FilterStep& st = f.step(s.q, s.v, s.a);
      modifying += st.mode == FilterMode::Modifying;
      yaw_limited += st.yaw_limited;
      yaw_assigned += st.distribution.yaw_assigned;
      benchmark::DoNotOptimize(st.tau.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(c.ref.size()));
  const double steps = static_cast<double>(state.iterations()) * static_cast<double>(c.ref.size());
  state.counters["modifying_share"] = modifying / steps;
  if (friction > 0) {
    state.counters["yaw_limited_share"] = yaw_limited / steps;
    state.counters["yaw_shared_share"] = yaw_assigned / steps;
  }
}
}  // namespace

static void BM_FilterGeometric(benchmark::State& s) { runFilter(s, DistributionMode::Auto); }
static void BM_FilterGeometricYawLimit(benchmark::State& s) { runFilter(s, DistributionMode::Auto, 0.7); }
static void BM_FilterIpopt(benchmark::State& s) { runFilter(s, DistributionMode::Optimised); }
BENCHMARK(BM_FilterGeometric)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FilterGeometricYawLimit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FilterIpopt)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
