// The output phase of a long clip against its pipeline, in the same run (issue 16 build item 3: all
// outputs at most 20 % of the pipeline's time; issue 18: the outputs add no more than a constant to
// the peak memory). The clip is the demo clip played forwards and backwards until it lasts
// MRAC_BENCH_OUTPUT_SECONDS (default 60 s of mocap); the pipeline runs once, timed (wall clock),
// before the benchmarks (CPU time of the process, and wall clock). Each benchmark writes one output of
// that clip (CPU time; the files go to the temporary folder) and reports
//   share_of_pipeline  its CPU time / the pipeline's CPU time for the same clip,
//   peak_rss_added_MB  what it adds to the process's peak RSS (VmHWM after the writer, reset with
//                      /proc/self/clear_refs before it, less VmRSS before it; malloc_trim first).
// scripts/output_bench.sh runs this and the peak RSS of `mrac run` on 1 and 10 minute clips.
#include <benchmark/benchmark.h>
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_csv.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/process.hpp"
#include "run_settings.hpp"

using namespace mrac;
namespace fs = std::filesystem;

namespace {
const Robot& robot() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

// The demo clip forwards, backwards, forwards ... (continuous: no jump at the seams) for `seconds`.
SkeletonMotion looped(const SkeletonMotion& m, double seconds) {
  SkeletonMotion out = m;
  const int want = static_cast<int>(seconds * m.rate) + 1, nj = m.jointCount();
  out.rotations.clear();
  out.translations.clear();
  out.num_frames = 0;
  for (int i = 0; out.num_frames < want; ++i) {
    const int period = 2 * (m.num_frames - 1), k = i % period, f = k < m.num_frames ? k : period - k;
    for (int j = 0; j < nj; ++j) out.rotations.push_back(m.rotation(f, j));
    for (int t = 0; t < m.num_tracks; ++t)
      out.translations.push_back(m.translations[static_cast<size_t>(f) * m.num_tracks + t]);
    ++out.num_frames;
  }
  return out;
}

double seconds() {
  const char* e = std::getenv("MRAC_BENCH_OUTPUT_SECONDS");
  return e ? std::atof(e) : 60.0;
}

fs::path g_dir;  // the outputs' folder, removed at the end

double cpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Clip {
  ClipOutput out;
  double pipeline_s = 0, pipeline_wall_s = 0;
  fs::path dir;
};
const Clip& clip() {
  static const Clip c = [] {
    Clip c;
    const SkeletonMotion m = looped(formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh"), seconds());
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpuSeconds();
    c.out = processMotion(robot(), m, PipelineOptions());
    c.pipeline_s = cpuSeconds() - cpu0;
    c.pipeline_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.dir = fs::temp_directory_path() / ("mrac_bench_outputs_" + std::to_string(::getpid()));
    fs::create_directories(c.dir);
    g_dir = c.dir;
    return c;
  }();
  return c;
}

long procStatusKb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(f, line))
    if (line.compare(0, k.size(), k) == 0) return std::atol(line.c_str() + k.size());
  return -1;
}

// Peak RSS added by `write` (MB), or -1 when the kernel cannot reset the peak.
double peakAdded(const std::function<void()>& write) {
  malloc_trim(0);
  const long before = procStatusKb("VmRSS");
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.close();
  if (!clear) return -1;
  write();
  return (procStatusKb("VmHWM") - before) / 1024.0;
}

void writer(benchmark::State& state, const std::function<void(const Clip&)>& write) {
  const Clip& c = clip();
  state.counters["peak_rss_added_MB"] = peakAdded([&] { write(c); });
  for (auto _ : state) write(c);
  state.counters["share_of_pipeline"] = benchmark::Counter(c.pipeline_s * static_cast<double>(state.iterations()),
                                                           benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["pipeline_cpu_s"] = c.pipeline_s;
  state.counters["pipeline_wall_s"] = c.pipeline_wall_s;
  state.counters["steps"] = c.out.result.steps();
}

formats::OutputMetadata metadata(const Clip& c) {
  formats::OutputMetadata meta;
  meta.report_json = formats::reportJson(c.out.report, "looped demo", "asimo");
  return meta;
}
std::string file(const Clip& c, const char* name) { return (c.dir / name).string(); }
}  // namespace

static void BM_OutputHdf5(benchmark::State& s) {
  writer(s, [](const Clip& c) { formats::writeHdf5(file(c, "clip.h5"), robot(), c.out.result, metadata(c)); });
}
static void BM_OutputRobotCsv(benchmark::State& s) {
  writer(s, [](const Clip& c) {
    formats::writeRobotCsvFile(file(c, "clip.robot.csv"), robot().model, c.out.result, c.out.report, {});
  });
}
static void BM_OutputReportJson(benchmark::State& s) {
  writer(s, [](const Clip& c) {
    formats::writeFileAtomic(file(c, "clip.report.json"), formats::reportJson(c.out.report, "looped demo", "asimo"));
  });
}
static void BM_OutputHtml(benchmark::State& s) {
  writer(s, [](const Clip& c) {
    formats::writeHtmlReport(file(c, "clip.html"), robot(), c.out.result, c.out.report, "looped demo");
  });
}
static void BM_OutputTrajectoryJson(benchmark::State& s) {
  writer(s, [](const Clip& c) {
    formats::writeTrajectoryJsonFile(file(c, "clip.trajectory.json"), robot().model, c.out.result);
  });
}
// What `mrac run` writes (tool::writeClipOutputs: HDF5, HTML, robot.csv, report JSON; with
// --json-trajectory yes also trajectory.json).
void allOutputs(benchmark::State& s, bool trajectory) {
  writer(s, [trajectory](const Clip& c) {
    tool::RunSettings settings;
    settings.json_trajectory = trajectory ? "yes" : "no";
    tool::ClipInputs in;
    in.clip_path = MRAC_DATA_DIR "/demo_reach_wave.bvh";
    in.params_json = "{}";
    tool::writeClipOutputs(tool::clipPaths(c.dir.string(), "all"), robot(), c.out, in, settings);
  });
}
static void BM_OutputAll(benchmark::State& s) { allOutputs(s, false); }
static void BM_OutputAllWithTrajectoryJson(benchmark::State& s) { allOutputs(s, true); }

BENCHMARK(BM_OutputHdf5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputRobotCsv)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputReportJson)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputHtml)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputTrajectoryJson)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputAll)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputAllWithTrajectoryJson)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (!g_dir.empty()) fs::remove_all(g_dir);
  return 0;
}
