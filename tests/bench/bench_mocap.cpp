// Mocap benchmarks: BVH and AMC parsing (MB/s, frames/s) from memory, BVH writing, and retargeting
// (frames/s) onto the bundled ASIMO-class robot. Clips come from the corpus (../shared/corpus or
// $MRAC_CORPUS_DIR); without it only the project's demo clip is measured. File reading from disk is
// not measured (the text is loaded once), nor is the robot loading.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mrac/formats/asf_amc_reader.hpp"
#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/bvh_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/mocap/retarget.hpp"

namespace {

using namespace mrac;

std::string corpusDir() {
  const char* env = std::getenv("MRAC_CORPUS_DIR");
  const std::string dir = env ? env : MRAC_CORPUS_DIR;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const Robot& asimo() {
  static const Robot r = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
  return r;
}

void parseBvh(benchmark::State& state, const std::string& path) {
  const std::string text = slurp(path);
  int frames = 0;
  for (auto _ : state) {
    const SkeletonMotion m = formats::readBvhString(text, path);
    frames = m.num_frames;
    benchmark::DoNotOptimize(m.rotations.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames) * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

void parseAmc(benchmark::State& state, const std::string& asf, const std::string& amc) {
  const formats::AsfSkeleton sk = formats::readAsfFile(asf);
  const std::string text = slurp(amc);
  int frames = 0;
  for (auto _ : state) {
    const SkeletonMotion m = formats::readAmcString(sk, text, amc);
    frames = m.num_frames;
    benchmark::DoNotOptimize(m.rotations.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames) * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

void writeBvh(benchmark::State& state, const std::string& path) {
  const SkeletonMotion m = formats::readBvhFile(path);
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = formats::writeBvhString(m);
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(bytes));
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(m.num_frames) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void retargetClip(benchmark::State& state, const std::string& path, int skip, TaskMode tasks) {
  formats::BvhReadOptions o;
  o.skip_frames = skip;
  const SkeletonMotion m = formats::readBvhFile(path, o);
  RetargetOptions ro;
  ro.tasks = tasks;
  const RetargetModel model = makeRetargetModel(m, asimo(), ro);
  RetargetData data(m);
  LandmarkFrame out;
  int f = 0;
  for (auto _ : state) {
    retargetFrame(model, data, m, f, out);
    benchmark::DoNotOptimize(out.p.data());
    if (++f == m.num_frames) f = 0;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["joints"] = m.jointCount();
}

void retargetSetup(benchmark::State& state, const std::string& path, int skip) {
  formats::BvhReadOptions o;
  o.skip_frames = skip;
  const SkeletonMotion m = formats::readBvhFile(path, o);
  for (auto _ : state) benchmark::DoNotOptimize(makeRetargetModel(m, asimo()).leg_scale);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const std::string demo = std::string(MRAC_DATA_DIR) + "/demo_reach_wave.bvh";
  benchmark::RegisterBenchmark("parse_bvh/demo_reach_wave", parseBvh, demo)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("retarget_frame/demo_reach_wave", retargetClip, demo, 0, TaskMode::WholeBody);
  benchmark::RegisterBenchmark("retarget_frame_upper_body/demo_reach_wave", retargetClip, demo, 0, TaskMode::UpperBody);
  const std::string c = corpusDir();
  if (c.empty()) {
    std::fprintf(stderr, "corpus folder not found (%s; set MRAC_CORPUS_DIR): measuring the demo clip only\n",
                 MRAC_CORPUS_DIR);
  } else {
    const std::string daz = c + "/mocap/cmu-bvh/13_10.bvh", mb = c + "/mocap/cmu-bvh/13_26.bvh",
                      bandai = c + "/mocap/bandai/dataset-1_punch_normal_001.bvh";
    benchmark::RegisterBenchmark("parse_bvh/13_10_daz", parseBvh, daz)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("parse_bvh/13_26_motionbuilder", parseBvh, mb)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("parse_bvh/bandai_punch", parseBvh, bandai)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("parse_amc/131_04_dance", parseAmc, c + "/mocap/cmu-asfamc/131-dance.asf",
                                 c + "/mocap/cmu-asfamc/131_04-dance.amc")
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("write_bvh/13_10_daz", writeBvh, daz)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("retarget_frame/13_10_daz", retargetClip, daz, 8, TaskMode::WholeBody);
    benchmark::RegisterBenchmark("retarget_frame_upper_body/13_10_daz", retargetClip, daz, 8, TaskMode::UpperBody);
    benchmark::RegisterBenchmark("retarget_setup/13_10_daz", retargetSetup, daz, 8)->Unit(benchmark::kMicrosecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
