// Dynamics benchmarks: ours against MuJoCo 2.2.2 in the same binary, on the same robot (MuJoCo loads
// the MJCF formats::writeMjcf writes from the same URDF description), at one random state per robot
// (fixed seed). What each benchmark includes is listed in docs/performance.md; in short:
//
//   RNEA  ours: rnea (FK positions + velocity/acceleration pass + backward pass)
//         MuJoCo: mj_kinematics + mj_comPos + mj_comVel + mj_rne(flg_acc = 1)
//   CRBA  ours: crba (FK positions + composite inertias + M)
//         MuJoCo: mj_kinematics + mj_comPos + mj_crb
//   FD    ours: aba (FK positions included)
//         MuJoCo: mj_kinematics + mj_comPos + mj_crb + mj_factorM + mj_comVel + mj_rne(flg_acc = 0) + mj_solveM
//   FK    ours: forwardKinematics(q) (body placements)
//         MuJoCo: mj_kinematics (body, inertial-frame, joint-axis and site placements)
//   Jac   one foot frame, kinematics already computed: ours frameJacobian; MuJoCo mj_jac at the frame origin
//
// Corpus robots (H1, TALOS) are skipped when the corpus folder is absent. Run:
//   ./build/tests/bench/mrac_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mrac/aba.hpp"
#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"

#if MRAC_WITH_MUJOCO
#include "mrac/formats/mjcf_writer.hpp"
#include "mujoco_util.hpp"
#endif

using namespace mrac;

namespace {

// One robot at one random state, for both libraries.
struct Fixture {
  std::string name;
  Robot robot;
  std::unique_ptr<Data> data;
  VecX q, v, a, tau;
  int frame = -1;  // the Jacobian's frame: the right sole
#if MRAC_WITH_MUJOCO
  test::MjModelPtr m;
  test::MjDataPtr d;
  test::MjMap map;
  std::vector<mjtNum> out;
#endif
};

std::vector<std::unique_ptr<Fixture>> g_fixtures;

std::string corpusDir() {
  const char* env = std::getenv("MRAC_CORPUS_DIR");
  const std::string dir = env ? env : MRAC_CORPUS_DIR;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

Fixture* makeFixture(const std::string& dir, const std::string& urdf) {
  auto f = std::make_unique<Fixture>();
  const formats::RobotFiles files = formats::readRobotFiles(dir, urdf);
  f->robot = buildRobot(files.urdf, files.config);
  f->name = f->robot.model.name;
  const Model& model = f->robot.model;
  f->data = std::make_unique<Data>(model);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  f->q = randomConfiguration(model, rng);
  f->v = VecX::NullaryExpr(model.nv, [&]() { return 2.0 * u(rng); });
  f->a = VecX::NullaryExpr(model.nv, [&]() { return 3.0 * u(rng); });
  f->tau = rnea(model, *f->data, f->q, f->v, f->a);
  f->frame = f->robot.feet[kRight].sole_frame;
#if MRAC_WITH_MUJOCO
  // Fixed links fused (fusestatic): MuJoCo then has one body per moving body, as our Model.
  formats::MjcfOptions opt;
  opt.fuse_fixed_links = true;
  f->m = test::loadMjcf(formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), opt));
  f->d.reset(mj_makeData(f->m.get()));
  f->map = test::mapModels(model, f->m.get());
  f->out.resize(f->m->nv);
  test::setMujocoState(model, f->map, f->m.get(), f->d.get(), f->q, f->v, f->a);
  // The same computation: MuJoCo's inverse dynamics at this state equals ours (to MuJoCo's own
  // re-diagonalisation of the fused inertias, ~1e-7; unfused, the oracle test holds 1e-9).
  mj_kinematics(f->m.get(), f->d.get());
  mj_comPos(f->m.get(), f->d.get());
  mj_comVel(f->m.get(), f->d.get());
  mj_rne(f->m.get(), f->d.get(), 1, f->out.data());
  const VecX tau_mj = test::forceFromMujoco(model, f->map, f->q, f->out.data());
  const double err = (f->tau - tau_mj).norm() / std::max(1.0, tau_mj.norm());
  if (!(err < 1e-6)) {
    std::fprintf(stderr, "mrac_bench: %s: ours and MuJoCo's inverse dynamics differ (rel %.2e)\n", f->name.c_str(),
                 err);
    std::exit(1);
  }
  // MuJoCo's forward dynamics input: τ in MuJoCo's coordinates (qfrc_applied), T⁻ᵀ τ_ours.
  const MatX T = test::velocityMap(model, f->map, f->q);
  const VecX tau_mj_coords = T.transpose().fullPivLu().solve(f->tau);
  for (int k = 0; k < f->m->nv; ++k) f->d->qfrc_applied[k] = tau_mj_coords(k);
#endif
  g_fixtures.push_back(std::move(f));
  return g_fixtures.back().get();
}

// --- ours -----------------------------------------------------------------------------------------
void oursRnea(benchmark::State& st, Fixture* f) {
  for (auto _ : st) benchmark::DoNotOptimize(rnea(f->robot.model, *f->data, f->q, f->v, f->a).data());
}
void oursCrba(benchmark::State& st, Fixture* f) {
  for (auto _ : st) benchmark::DoNotOptimize(crba(f->robot.model, *f->data, f->q).data());
}
void oursAba(benchmark::State& st, Fixture* f) {
  for (auto _ : st) benchmark::DoNotOptimize(aba(f->robot.model, *f->data, f->q, f->v, f->tau).data());
}
void oursFk(benchmark::State& st, Fixture* f) {
  for (auto _ : st) {
    forwardKinematics(f->robot.model, *f->data, f->q);
    benchmark::DoNotOptimize(f->data->oMi.back().p.data());
  }
}
void oursJacobian(benchmark::State& st, Fixture* f) {
  forwardKinematics(f->robot.model, *f->data, f->q);
  for (auto _ : st) benchmark::DoNotOptimize(frameJacobian(f->robot.model, *f->data, f->frame).data());
}

#if MRAC_WITH_MUJOCO
// --- MuJoCo ---------------------------------------------------------------------------------------
// Every benchmark starts from the fixture's state (mj_forward overwrites qacc).
void reset(Fixture* f) { test::setMujocoState(f->robot.model, f->map, f->m.get(), f->d.get(), f->q, f->v, f->a); }
void mujocoRnea(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  for (auto _ : st) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 1, f->out.data());
    benchmark::DoNotOptimize(f->out.data());
  }
}
void mujocoCrba(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  for (auto _ : st) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    benchmark::DoNotOptimize(d->qM);
  }
}
void mujocoFd(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  for (auto _ : st) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_factorM(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 0, d->qfrc_bias);
    for (int k = 0; k < m->nv; ++k) f->out[k] = d->qfrc_applied[k] - d->qfrc_bias[k];
    mj_solveM(m, d, d->qacc, f->out.data(), 1);
    benchmark::DoNotOptimize(d->qacc);
  }
}
void mujocoForward(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  for (auto _ : st) {
    mj_forward(m, d);
    benchmark::DoNotOptimize(d->qacc);
  }
}
void mujocoFk(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  for (auto _ : st) {
    mj_kinematics(m, d);
    benchmark::DoNotOptimize(d->xpos);
  }
}
void mujocoJacobian(benchmark::State& st, Fixture* f) {
  reset(f);
  mjModel* m = f->m.get();
  mjData* d = f->d.get();
  mj_kinematics(m, d);
  mj_comPos(m, d);
  const Frame& fr = f->robot.model.frames[f->frame];
  const int body = mj_name2id(m, mjOBJ_BODY, f->robot.model.body_name[fr.body].c_str());
  forwardKinematics(f->robot.model, *f->data, f->q);
  const Vec3 point = framePlacement(f->robot.model, *f->data, f->frame).p;
  std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
  for (auto _ : st) {
    mj_jac(m, d, jacp.data(), jacr.data(), point.data(), body);
    benchmark::DoNotOptimize(jacp.data());
    benchmark::DoNotOptimize(jacr.data());
  }
}
#endif

void registerRobot(Fixture* f) {
  auto reg = [&](const std::string& algo, const std::string& lib, void (*fn)(benchmark::State&, Fixture*)) {
    benchmark::RegisterBenchmark((algo + "/" + f->name + "/" + lib).c_str(), fn, f)
        ->ComputeStatistics("min", [](const std::vector<double>& x) { return *std::min_element(x.begin(), x.end()); });
  };
  reg("RNEA", "ours", oursRnea);
  reg("CRBA", "ours", oursCrba);
  reg("FD", "ours_aba", oursAba);
  reg("FK", "ours", oursFk);
  reg("Jac", "ours", oursJacobian);
#if MRAC_WITH_MUJOCO
  reg("RNEA", "mujoco", mujocoRnea);
  reg("CRBA", "mujoco", mujocoCrba);
  reg("FD", "mujoco_pieces", mujocoFd);
  reg("FD", "mujoco_mj_forward", mujocoForward);
  reg("FK", "mujoco", mujocoFk);
  reg("Jac", "mujoco", mujocoJacobian);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  registerRobot(makeFixture(MRAC_MODELS_DIR "/asimo", ""));
  const std::string corpus = corpusDir();
  if (corpus.empty()) {
    std::fprintf(stderr, "mrac_bench: corpus folder not found (%s; set MRAC_CORPUS_DIR): H1 and TALOS skipped\n",
                 MRAC_CORPUS_DIR);
  } else {
    registerRobot(makeFixture(MRAC_MODELS_DIR "/h1", corpus + "/robots/unitree_h1/h1.urdf"));
    registerRobot(makeFixture(MRAC_MODELS_DIR "/talos", corpus + "/robots/pal_talos/talos_reduced.urdf"));
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
