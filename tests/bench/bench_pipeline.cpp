// Whole-pipeline throughput per core: parse + retarget + IK + filter (+ writing the outputs), in mocap
// frames per second, on the demo clip and on corpus clips (skipped when the corpus is absent).
// `mrac batch --jobs 2` runs one such pipeline per core.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/optimise/foot_zmp_solver.hpp"
#include "mrac/pipeline/process.hpp"

using namespace mrac;
namespace fs = std::filesystem;

// As the `mrac` CLI does (tool/main.cpp): Ipopt's linear solver is the program's choice.
static const bool kDenseMa27 = mrac::optimise::registerDenseMa27();

namespace {
const Robot& robot() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

void pipeline(benchmark::State& state, const std::string& clip, bool write) {
  if (!fs::exists(clip)) {
    state.SkipWithError(("clip not found: " + clip).c_str());
    return;
  }
  PipelineOptions o;
  o.retarget.tasks = TaskMode::Auto;  // as `mrac run` (CMU 13_26: upper-body, the whole clip balanced)
  const fs::path out = fs::temp_directory_path() / "mrac_bench_pipeline";
  fs::create_directories(out);
  long frames = 0, steps = 0;
  double mocap_seconds = 0;
  for (auto _ : state) {
    const SkeletonMotion m = formats::readClip(clip);
    const ClipOutput r = processMotion(robot(), m, o);
    if (write) {
      formats::OutputMetadata meta;
      meta.report_json = formats::reportJson(r.report, clip, "asimo");
      formats::writeHdf5((out / "clip.h5").string(), robot(), r.result, meta);
      formats::writeFileAtomic((out / "clip.report.json").string(), meta.report_json);
      formats::writeHtmlReport((out / "clip.html").string(), robot(), r.result, r.report, "clip");
    }
    frames += m.num_frames;
    steps += r.result.steps();
    mocap_seconds += m.num_frames / m.rate;
  }
  // Control steps of the output (200 Hz: 1.67 per 120 Hz mocap frame, 6.7 per 30 Hz one): issue 16's unit.
  state.counters["output_steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["mocap_frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  // Mocap seconds processed per second (real-time factor); 60 / this = seconds per minute of mocap.
  state.counters["mocap_s_per_s"] = benchmark::Counter(mocap_seconds, benchmark::Counter::kIsRate);
  fs::remove_all(out);
}
}  // namespace

static void BM_PipelineDemo(benchmark::State& s) { pipeline(s, MRAC_DATA_DIR "/demo_reach_wave.bvh", false); }
static void BM_PipelineDemoWithOutputs(benchmark::State& s) { pipeline(s, MRAC_DATA_DIR "/demo_reach_wave.bvh", true); }
static void BM_PipelineCmu13_26WithOutputs(benchmark::State& s) {
  pipeline(s, MRAC_CORPUS_DIR "/mocap/cmu-bvh/13_26.bvh", true);
}
static void BM_PipelineBandaiWaveWithOutputs(benchmark::State& s) {
  pipeline(s, MRAC_CORPUS_DIR "/mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", true);
}
BENCHMARK(BM_PipelineDemo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PipelineDemoWithOutputs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PipelineBandaiWaveWithOutputs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PipelineCmu13_26WithOutputs)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
