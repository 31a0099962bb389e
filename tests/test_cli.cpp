// The built `mrac` binary end to end: run on the demo clip and on corpus clips, batch with bad clips
// among good ones, batch killed mid-way and resumed, report regeneration. Outputs are opened with the
// HDF5 library.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <cmath>
#include <map>
#include <cstdio>
#include <random>

#include <hdf5.h>

#include "mrac/formats/hdf5_reader.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int runMrac(const std::string& args, std::string* output = nullptr) {
  const std::string log = (fs::temp_directory_path() / ("mrac_cli_" + std::to_string(::getpid()) + ".log")).string();
  const int rc = std::system((std::string(MRAC_BINARY) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  if (output) *output = ss.str();
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string fileText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mrac_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A BVH with only the first `frames` frames of `src` (same header).
void trimBvh(const std::string& src, const fs::path& dst, int frames) {
  std::ifstream in(src);
  std::ofstream out(dst);
  std::string line;
  int motion_line = -1, k = 0;
  while (std::getline(in, line)) {
    if (line.rfind("Frames:", 0) == 0) {
      out << "Frames: " << frames << "\n";
      continue;
    }
    if (motion_line >= 0 && line.rfind("Frame Time", 0) != 0) {
      if (k++ >= frames) break;
    }
    if (line.rfind("MOTION", 0) == 0) motion_line = 1;
    out << line << "\n";
  }
}

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

void expectCompleteOutputs(const fs::path& dir, const std::string& name) {
  for (const char* ext : {".h5", ".report.json", ".html", ".robot.csv"})
    EXPECT_TRUE(fs::exists(dir / (name + ext))) << name << ext;
  const mrac::formats::ClipFile f = mrac::formats::readClipOutput((dir / (name + ".h5")).string());
  EXPECT_GT(f.result.steps(), 0);
  EXPECT_EQ(f.result.q.rows(), f.result.steps());
  EXPECT_EQ(readJson(dir / (name + ".report.json"))["steps"].get<int>(), f.result.steps());
}

void expectNoTemporaries(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << "left behind: " << e.path();
}

}  // namespace

TEST(Cli, RunOnTheDemoClip) {
  const fs::path out = tempDir("run");
  std::string log;
  const int rc = runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh -o " + out.string(), &log);
  ASSERT_EQ(rc, 0) << log;
  expectCompleteOutputs(out, "demo_reach_wave");
  const json rep = readJson(out / "demo_reach_wave.report.json");
  EXPECT_NE(rep["verdict"], "infeasible") << rep.dump(2);
  EXPECT_LE(rep["filtered"]["time_outside_s"].get<double>(), 0.0);
  EXPECT_LE(rep["limit_use"]["peak_velocity"].get<double>(), 1.0);
  EXPECT_LE(rep["limit_use"]["peak_position"].get<double>(), 1.0 + 1e-9);
  EXPECT_EQ(rep["input"]["clip_sha256"].get<std::string>().size(), 64u);
  // The trajectory JSON for a short clip, and the CSV header names the URDF joints.
  EXPECT_TRUE(fs::exists(out / "demo_reach_wave.trajectory.json"));
  // Its comment lines give the units, the status and usable_until_s; it starts and ends at rest.
  std::ifstream csv(out / "demo_reach_wave.robot.csv");
  std::string header, comments;
  while (std::getline(csv, header) && header.rfind("#", 0) == 0) comments += header + "\n";
  EXPECT_EQ(header.rfind("time,", 0), 0u);
  EXPECT_NE(header.find("r_knee"), std::string::npos);
  EXPECT_NE(comments.find("# units: time s; joint positions rad"), std::string::npos) << comments;
  EXPECT_NE(comments.find("# status: complete"), std::string::npos) << comments;
  EXPECT_NE(comments.find("# usable_until_s: " + std::to_string(rep["usable_until_s"].get<double>()).substr(0, 4)),
            std::string::npos) << comments;
  EXPECT_TRUE(rep["trajectory"]["ends_at_rest"].get<bool>()) << rep.dump(2);
  EXPECT_LT(rep["trajectory"]["start_speed"].get<double>(), 1e-2) << rep.dump(2);
  // mrac report regenerates the same verdict.
  ASSERT_EQ(runMrac("report " + (out / "demo_reach_wave.h5").string(), &log), rep["verdict"] == "infeasible" ? 5 : 0) << log;
  EXPECT_EQ(readJson(out / "demo_reach_wave.report.json")["verdict"], rep["verdict"]);
  expectNoTemporaries(out);
  fs::remove_all(out);
}

TEST(Cli, ParametersFromJsonAndFlags) {
  const fs::path out = tempDir("params");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 240);
  {
    std::ofstream p(out / "params.json");
    p << R"({"rate": 100, "margin": 0.02, "speed": 1.0})";
  }
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " --params " + (out / "params.json").string() +
                        " --margin 0.01 -o " + (out / "o").string(),
                    &log),
            0)
      << log;
  const json rep = readJson(out / "o" / "short.report.json");
  EXPECT_DOUBLE_EQ(rep["input"]["parameters"]["rate"].get<double>(), 100.0);    // from the file
  EXPECT_DOUBLE_EQ(rep["input"]["parameters"]["margin"].get<double>(), 0.01);   // the flag wins
  EXPECT_DOUBLE_EQ(rep["rate_hz"].get<double>(), 100.0);
  {
    std::ofstream p(out / "bad.json");
    p << R"({"rate": 100, "no_such_parameter": 1})";
  }
  EXPECT_EQ(runMrac("run " + (out / "short.bvh").string() + " --params " + (out / "bad.json").string(), &log), 2);
  EXPECT_NE(log.find("no_such_parameter"), std::string::npos) << log;
  fs::remove_all(out);
}

TEST(Cli, BadClipGetsAClearError) {
  const fs::path out = tempDir("bad");
  {
    std::ofstream b(out / "broken.bvh");
    b << "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
         "}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 0 0 0 0 0\n0 0 0\n";
  }
  std::string log;
  EXPECT_EQ(runMrac("run " + (out / "broken.bvh").string() + " -o " + out.string(), &log), 3);
  EXPECT_NE(log.find("broken.bvh:11"), std::string::npos) << log;  // file and line
  fs::remove_all(out);
}

TEST(Cli, BatchReportsBadClipsAndGoesOn) {
  const fs::path in = tempDir("batch_in"), out = tempDir("batch_out");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "good_a.bvh", 200);
  fs::create_directories(in / "sub");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "sub" / "good_b.bvh", 150);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "corrupt.bvh", 100);
  fs::resize_file(in / "corrupt.bvh", fs::file_size(in / "corrupt.bvh") - 2000);  // truncated motion
  std::ofstream(in / "empty.bvh").close();
  {
    std::ofstream b(in / "binary.bvh", std::ios::binary);
    for (int i = 0; i < 4096; ++i) b.put(static_cast<char>((i * 7919) & 0xff));
  }
  std::string log;
  const int rc = runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log);
  EXPECT_EQ(rc, 7) << log;  // some clips failed: one fixed code, the counts on the last line
  EXPECT_NE(log.find("3 failed"), std::string::npos) << log;
  expectCompleteOutputs(out, "good_a");
  expectCompleteOutputs(out, "sub_good_b");
  const json summary = readJson(out / "summary.json");
  ASSERT_EQ(summary.size(), 5u);
  int failed = 0;
  for (const auto& r : summary) {
    if (r["status"] == "failed") {
      ++failed;
      EXPECT_NE(r["summary"].get<std::string>().find(r["clip"].get<std::string>()), std::string::npos)
          << "the error names the file: " << r.dump();
    }
  }
  EXPECT_EQ(failed, 3);
  EXPECT_TRUE(fs::exists(out / "summary.csv"));
  EXPECT_TRUE(fs::exists(out / "index.html"));
  expectNoTemporaries(out);
  // A second run redoes nothing.
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string(), &log), 7) << log;
  EXPECT_NE(log.find("2 up to date"), std::string::npos) << log;
  fs::remove_all(in);
  fs::remove_all(out);
}

TEST(Cli, BatchKilledMidwayResumesWithoutRedoingOrCorruption) {
  const fs::path in = tempDir("kill_in"), out = tempDir("kill_out");
  for (int k = 0; k < 6; ++k) trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 300);
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(MRAC_BINARY, MRAC_BINARY, "batch", in.c_str(), "-o", out.c_str(), "--jobs", "1", nullptr);
    _exit(127);
  }
  // Kill once at least one clip is finished (its report exists) but not all.
  for (int i = 0; i < 600; ++i) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(out)) n += e.path().string().find(".report.json") != std::string::npos;
    if (n >= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  std::vector<std::string> finished;
  for (const auto& e : fs::directory_iterator(out))
    if (e.path().string().find(".report.json") != std::string::npos) finished.push_back(e.path().string());
  ASSERT_GE(finished.size(), 1u);
  std::map<std::string, fs::file_time_type> mtimes;
  for (const auto& f : finished) mtimes[f] = fs::last_write_time(f);
  // Partial outputs of the killed clip stay under temporary names only; a rerun cleans up by renaming.
  std::string log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log), 0) << log;
  for (int k = 0; k < 6; ++k) expectCompleteOutputs(out, "clip" + std::to_string(k));
  for (const auto& [f, t] : mtimes) EXPECT_EQ(fs::last_write_time(f), t) << f << " was redone";
  expectNoTemporaries(out);  // the killed run's temporaries are removed by the next run
  EXPECT_NE(log.find(std::to_string(finished.size()) + " up to date"), std::string::npos) << log;
  fs::remove_all(in);
  fs::remove_all(out);
}

TEST(Cli, InspectDescribesRobotsClipsAndOutputs) {
  std::string log;
  ASSERT_EQ(runMrac("inspect", &log), 0) << log;
  EXPECT_NE(log.find("54.000 kg"), std::string::npos) << log;
  ASSERT_EQ(runMrac("inspect " MRAC_DATA_DIR "/demo_reach_wave.bvh", &log), 0) << log;
  EXPECT_NE(log.find("1320 at 120.000 Hz"), std::string::npos) << log;
  EXPECT_NE(log.find("cgspeed-daz naming"), std::string::npos) << log;
  const fs::path out = tempDir("inspect");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " -o " + out.string(), &log), 0) << log;
  ASSERT_EQ(runMrac("inspect " + (out / "short.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find("verdict      feasible"), std::string::npos) << log;
  EXPECT_EQ(runMrac("inspect /nonexistent.bvh", &log), 3);
  fs::remove_all(out);
}

TEST(Cli, RunOnCorpusClips) {
  MRAC_REQUIRE_CORPUS(corpus);
  const fs::path out = tempDir("corpus");
  std::string log;
  // A standing Bandai clip and a CMU ASF/AMC clip: complete outputs and a verdict either way.
  EXPECT_EQ(runMrac("run " + corpus + "/mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh -o " + out.string(), &log), 0) << log;
  expectCompleteOutputs(out, "dataset-2_wave-right-hand_normal_001");
  const int rc = runMrac("run " + corpus + "/mocap/cmu-asfamc/07_05-walk.amc -o " + out.string(), &log);
  EXPECT_TRUE(rc == 0 || rc == 5) << log;  // 5: infeasible, with the reason in the report
  expectCompleteOutputs(out, "07_05-walk");
  const json rep = readJson(out / "07_05-walk.report.json");
  EXPECT_FALSE(rep["reasons"].empty());
  EXPECT_TRUE(rep["finite"].get<bool>());
  fs::remove_all(out);
}

TEST(Cli, VerifyReplaysInMujocoAndKeepsTheRestOfTheFile) {
  const fs::path out = tempDir("verify");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 480);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " -o " + out.string(), &log), 0) << log;
  const mrac::formats::ClipFile before = mrac::formats::readClipOutput((out / "short.h5").string());
  EXPECT_FALSE(before.verification.has_value());
  ASSERT_EQ(before.result.reference_q.rows(), before.result.steps());  // the reference is recorded

  ASSERT_EQ(runMrac("verify " + (out / "short.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find("MuJoCo: filtered stands"), std::string::npos) << log;
  const mrac::formats::ClipFile after = mrac::formats::readClipOutput((out / "short.h5").string());
  ASSERT_TRUE(after.verification.has_value());
  const auto& v = *after.verification;
  EXPECT_EQ(v.filtered.verdict, mrac::verify::ReplayVerdict::Stands);
  ASSERT_TRUE(v.has_reference);
  EXPECT_EQ(v.filtered.series.time.rows(), after.result.steps());
  // The rest of the file is as it was (rewritten, not recomputed).
  EXPECT_EQ(after.result.q.data, before.result.q.data);
  EXPECT_EQ(after.result.tau.data, before.result.tau.data);
  EXPECT_EQ(after.result.reference_tau.data, before.result.reference_tau.data);
  EXPECT_EQ(after.attributes.at("clip_sha256"), before.attributes.at("clip_sha256"));
  const json rep = readJson(out / "short.report.json");
  ASSERT_TRUE(rep.contains("verify")) << rep.dump(2);
  EXPECT_EQ(rep["verify"]["filtered"]["verdict"], "stands");
  EXPECT_TRUE(rep.contains("input"));  // carried over
  std::ifstream html(out / "short.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("id=\"verify-filtered\""), std::string::npos);
  EXPECT_NE(page.find("simulated CoP vs ZMP"), std::string::npos);
  // A report regenerated later keeps the simulation.
  ASSERT_EQ(runMrac("report " + (out / "short.h5").string() + " --figures " + (out / "fig").string(), &log), 0) << log;
  EXPECT_TRUE(readJson(out / "short.report.json").contains("verify"));
  EXPECT_TRUE(fs::exists(out / "fig" / "short.sim_filtered_cop_x.svg"));
  EXPECT_TRUE(fs::exists(out / "fig" / "short.zmp_top.svg"));
  expectNoTemporaries(out);
}

TEST(Cli, RunWithVerifyWritesTheSimulation) {
  const fs::path out = tempDir("runverify");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 240);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " --verify -o " + out.string(), &log), 0) << log;
  const json rep = readJson(out / "short.report.json");
  EXPECT_EQ(rep["verify"]["filtered"]["verdict"], "stands") << rep.dump(2);
  EXPECT_EQ(rep["verify"]["reference"]["verdict"], "stands");
  EXPECT_TRUE(rep["input"]["parameters"].contains("verify"));
  EXPECT_EQ(rep["verify"]["scope"].get<std::string>().rfind("simulated ", 0), 0u) << rep.dump(2);
  // A missing or foreign file is refused with its name.
  EXPECT_EQ(runMrac("verify " + (out / "short.report.json").string(), &log), 3);
  EXPECT_NE(log.find("short.report.json"), std::string::npos) << log;
}


// `--robot models/asimo` typed in the source folder: report and verify find the robot from any other
// folder (the outputs record resolved paths).
TEST(Cli, ARobotGivenByARelativePathIsFoundFromAnotherFolder) {
  const fs::path out = tempDir("relrobot");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  const std::string cmd = "cd " MRAC_MODELS_DIR "/.. && " MRAC_BINARY " run " + (out / "short.bvh").string() +
                          " --robot models/asimo -o " + out.string() + " > " + (out / "run.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << fileText(out / "run.log");
  std::string log;
  ASSERT_EQ(runMrac("report " + (out / "short.h5").string(), &log), 0) << log;
  ASSERT_EQ(runMrac("inspect " + (out / "short.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find(fs::absolute(MRAC_MODELS_DIR "/asimo/asimo.json").lexically_normal().string()), std::string::npos) << log;
  fs::remove_all(out);
}

// robot.csv with the optional columns: efforts (the output torques) and the base pose, in the order the
// header names them.
TEST(Cli, RobotCsvWithEffortsAndTheBasePose) {
  const fs::path out = tempDir("csvcols");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " --csv-effort --csv-base -o " + out.string(), &log), 0) << log;
  std::ifstream csv(out / "short.robot.csv");
  std::string header, row;
  while (std::getline(csv, header) && header.rfind("#", 0) == 0) {
  }
  std::getline(csv, row);
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream in(s);
    for (std::string x; std::getline(in, x, ',');) v.push_back(x);
    return v;
  };
  const std::vector<std::string> h = split(header), r = split(row);
  ASSERT_EQ(h.size(), r.size());
  const size_t nj = (h.size() - 1 - 7) / 3;
  EXPECT_EQ(h.size(), 1 + 3 * nj + 7);
  EXPECT_EQ(h[1 + 2 * nj], h[1] + "_effort");
  EXPECT_EQ(h[1 + 3 * nj], "base_x");
  EXPECT_EQ(h.back(), "base_qz");
  EXPECT_NEAR(std::stod(r[1 + 3 * nj + 3]), 1.0, 1e-3);  // standing upright: qw = 1
  EXPECT_GT(std::stod(r[1 + 3 * nj + 2]), 0.3);          // the pelvis above the floor
  double effort = 0;
  for (size_t j = 0; j < nj; ++j) effort = std::max(effort, std::abs(std::stod(r[1 + 2 * nj + j])));
  EXPECT_GT(effort, 1.0);  // the legs carry the robot
  fs::remove_all(out);
}

// A feasible clip whose replay falls has its own exit code (6), distinct from "infeasible" (5), in run
// --verify and in verify. The legs' PD at 0.05 Hz cannot hold the robot up: the simulation falls.
TEST(Cli, AReplayThatFallsIsExit6NotInfeasible) {
  const fs::path out = tempDir("replayfalls");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 240);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " --verify --pd-leg-bandwidth 0.05 -o " + out.string(), &log), 6)
      << log;
  const json rep = readJson(out / "short.report.json");
  EXPECT_NE(rep["verdict"], "infeasible") << rep.dump(2);
  EXPECT_NE(rep["verify"]["filtered"]["verdict"], "stands") << rep.dump(2);
  EXPECT_EQ(runMrac("verify " + (out / "short.h5").string() + " --pd-leg-bandwidth 0.05", &log), 6) << log;
  EXPECT_EQ(runMrac("verify " + (out / "short.h5").string(), &log), 0) << log;
}
// verify --mode closed-loop: the MRAC filter on the recorded reference drives the torque-controlled
// robot; its group verify/closed_loop, its report section and its figures (paper figs. 8, 9) are
// added, and everything else, the PD replays of an earlier verify included, stays as it was.
TEST(Cli, VerifyClosedLoopAddsItsGroupAndKeepsTheRest) {
  const fs::path out = tempDir("closedloop");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 360);
  const std::string h5 = (out / "short.h5").string();
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " -o " + out.string(), &log), 0) << log;
  ASSERT_EQ(runMrac("verify " + h5, &log), 0) << log;
  const mrac::formats::ClipFile before = mrac::formats::readClipOutput(h5);
  ASSERT_TRUE(before.verification.has_value());
  EXPECT_FALSE(before.closed_loop.has_value());
  EXPECT_EQ(before.result.reference_a.rows(), before.result.steps());  // the reference acceleration is recorded
  const json rep_before = readJson(out / "short.report.json");

  ASSERT_EQ(runMrac("verify " + h5 + " --mode closed-loop", &log), 0) << log;
  EXPECT_NE(log.find("MuJoCo closed loop at 1000 Hz: stands"), std::string::npos) << log;
  const mrac::formats::ClipFile after = mrac::formats::readClipOutput(h5);
  ASSERT_TRUE(after.closed_loop.has_value());
  const auto& c = *after.closed_loop;
  EXPECT_EQ(c.replay.verdict, mrac::verify::ReplayVerdict::Stands);
  EXPECT_EQ(c.control_rate, 1000.0);
  EXPECT_EQ(c.replay.series.time.rows(), (after.result.steps() - 1) * 5 + 1);
  EXPECT_EQ(c.filter.tau.rows(), c.replay.series.time.rows());
  EXPECT_LT(c.output_agreement.p95, 1e-3);
  EXPECT_EQ(c.simulator.find("MuJoCo"), std::string::npos) << c.simulator;  // the writer adds the name once
  // The rest of the file, the PD replays included, as it was.
  EXPECT_EQ(after.result.q.data, before.result.q.data);
  EXPECT_EQ(after.result.reference_a.data, before.result.reference_a.data);
  ASSERT_TRUE(after.verification.has_value());
  const auto &v0 = *before.verification, &v1 = *after.verification;
  EXPECT_EQ(v1.simulator, v0.simulator);
  EXPECT_EQ(v1.filtered.series.cop.data, v0.filtered.series.cop.data);
  EXPECT_EQ(v1.reference.series.slip[1].data, v0.reference.series.slip[1].data);
  EXPECT_EQ(v1.filtered.reasons, v0.filtered.reasons);
  EXPECT_EQ(v1.filtered_agreement.p95, v0.filtered_agreement.p95);
  for (const auto& [k, text] : before.attributes)
    if (k != "report") EXPECT_EQ(after.attributes.at(k), text) << k;  // the report attribute gains closed_loop
  const json rep = readJson(out / "short.report.json");
  ASSERT_TRUE(rep.contains("closed_loop")) << rep.dump(2);
  EXPECT_EQ(rep["closed_loop"]["verdict"], "stands");
  EXPECT_EQ(rep["closed_loop"]["filter"]["control_rate_hz"], 1000.0);
  EXPECT_EQ(rep["closed_loop"]["filter"]["modification"], "exact");
  EXPECT_EQ(rep["verify"], rep_before["verify"]);
  std::ifstream html(out / "short.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("id=\"verify-closed-loop\""), std::string::npos);
  EXPECT_NE(page.find("fig. 8: actual vs desired-motion ZMP"), std::string::npos);
  EXPECT_NE(page.find("id=\"verify-filtered\""), std::string::npos);  // the PD section kept
  // Figures, and a later PD verify keeps the closed loop.
  ASSERT_EQ(runMrac("report " + h5 + " --figures " + (out / "fig").string(), &log), 0) << log;
  for (const char* f : {"closed_loop_fig8_x", "closed_loop_fig8_y", "closed_loop_fig9_x", "closed_loop_fig9_y"})
    EXPECT_TRUE(fs::exists(out / "fig" / ("short." + std::string(f) + ".svg"))) << f;
  EXPECT_TRUE(readJson(out / "short.report.json").contains("closed_loop"));
  ASSERT_EQ(runMrac("verify " + h5, &log), 0) << log;
  const mrac::formats::ClipFile again = mrac::formats::readClipOutput(h5);
  ASSERT_TRUE(again.closed_loop.has_value());
  EXPECT_EQ(again.closed_loop->replay.series.cop.data, c.replay.series.cop.data);
  EXPECT_EQ(again.closed_loop->filter.zmp_output.data, c.filter.zmp_output.data);
  EXPECT_TRUE(readJson(out / "short.report.json").contains("closed_loop"));
  EXPECT_EQ(runMrac("verify " + h5 + " --mode open-loop", &log), 2) << log;
  expectNoTemporaries(out);
  fs::remove_all(out);
}

TEST(Cli, BatchWithVerifySimulatesEveryClip) {
  const fs::path in = tempDir("batchverify_in"), out = tempDir("batchverify_out");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "a.bvh", 200);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "b.bvh", 150);
  std::string log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2 --verify", &log), 0) << log;
  for (const char* name : {"a", "b"}) {
    expectCompleteOutputs(out, name);
    EXPECT_EQ(readJson(out / (std::string(name) + ".report.json"))["verify"]["filtered"]["verdict"], "stands");
    EXPECT_TRUE(mrac::formats::readClipOutput((out / (std::string(name) + ".h5")).string()).verification.has_value());
  }
  for (const auto& r : readJson(out / "summary.json")) EXPECT_EQ(r["sim_verdict"], "stands") << r.dump();
  // Up to date on a second run, the simulation verdict kept in the summary.
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --verify", &log), 0) << log;
  EXPECT_NE(log.find("2 up to date"), std::string::npos) << log;
  for (const auto& r : readJson(out / "summary.json")) EXPECT_EQ(r["sim_verdict"], "stands") << r.dump();
  // Without --verify the parameters differ: the clips are redone, without simulation.
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string(), &log), 0) << log;
  EXPECT_FALSE(readJson(out / "a.report.json").contains("verify"));
  fs::remove_all(in);
  fs::remove_all(out);
}
// ---- Robustness (docs/robustness.md) ----------------------------------------------------------------

namespace {

pid_t startBatch(const fs::path& in, const fs::path& out, int jobs) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    const std::string j = std::to_string(jobs);
    execl(MRAC_BINARY, MRAC_BINARY, "batch", in.c_str(), "-o", out.c_str(), "--jobs", j.c_str(), nullptr);
    _exit(127);
  }
  return pid;
}

/// The report without what differs between two runs of the same input (timings).
json stableReport(const fs::path& p) {
  json j = readJson(p);
  j.erase("timing_s");
  return j;
}

void expectSameTables(const mrac::Table& a, const mrac::Table& b, const std::string& what) {
  EXPECT_EQ(a.cols, b.cols) << what;
  ASSERT_EQ(a.data.size(), b.data.size()) << what;
  for (size_t k = 0; k < a.data.size(); ++k)
    if (!(a.data[k] == b.data[k] || (std::isnan(a.data[k]) && std::isnan(b.data[k])))) {
      ADD_FAILURE() << what << " differs at " << k << ": " << a.data[k] << " vs " << b.data[k];
      return;
    }
}

}  // namespace

// SIGKILL at random points (seeded, bounded loop), then a run to the end: every clip's outputs are
// complete and the same as a clean run's, and nothing partial is left behind.
TEST(Cli, BatchKilledAtRandomPointsEndsIdenticalToACleanRun) {
  const fs::path in = tempDir("rkill_in"), clean = tempDir("rkill_clean"), out = tempDir("rkill_out");
  const int kClips = 6;
  for (int k = 0; k < kClips; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 180 + 40 * k);
  std::string log;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + clean.string() + " --jobs 2", &log), 0) << log;
  const double clean_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Killed again and again until a run gets through (at most kMaxKills): each restart resumes and is
  // killed at a random moment of its own work, so the kills land in different clips and files.
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> when(0.0, 0.35 * clean_s);
  constexpr int kMaxKills = 40;
  int kills = 0, finished = 0;
  for (; kills < kMaxKills && finished < kClips; ++kills) {
    const double delay = when(rng);
    const pid_t pid = startBatch(in, out, 2);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    // Whatever the moment, a clip is either finished (all outputs, report last) or has no report.
    finished = 0;
    int temporaries = 0;
    for (int k = 0; k < kClips; ++k) {
      const std::string name = "clip" + std::to_string(k);
      if (fs::exists(out / (name + ".report.json"))) {
        expectCompleteOutputs(out, name);
        ++finished;
      }
    }
    for (const auto& e : fs::directory_iterator(out)) temporaries += e.path().string().find(".tmp-") != std::string::npos;
    std::printf("kill %d after %.3f s: %d of %d clips finished, %d temporaries\n", kills, delay, finished, kClips, temporaries);
  }
  EXPECT_GE(kills, 3) << "the kills came too late to interrupt anything";
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log), 0) << log;
  expectNoTemporaries(out);
  for (int k = 0; k < kClips; ++k) {
    const std::string name = "clip" + std::to_string(k);
    SCOPED_TRACE(name);
    expectCompleteOutputs(out, name);
    EXPECT_EQ(fileText(out / (name + ".robot.csv")), fileText(clean / (name + ".robot.csv")));
    EXPECT_EQ(stableReport(out / (name + ".report.json")), stableReport(clean / (name + ".report.json")));
    const mrac::formats::ClipFile a = mrac::formats::readClipOutput((out / (name + ".h5")).string());
    const mrac::formats::ClipFile b = mrac::formats::readClipOutput((clean / (name + ".h5")).string());
    expectSameTables(a.result.q, b.result.q, "q");
    expectSameTables(a.result.tau, b.result.tau, "tau");
    expectSameTables(a.result.zmp_output, b.result.zmp_output, "zmp/output");
    expectSameTables(a.result.foot_force[0], b.result.foot_force[0], "feet/right/force");
    EXPECT_EQ(a.attributes.at("clip_sha256"), b.attributes.at("clip_sha256"));
  }
  fs::remove_all(in);
  fs::remove_all(clean);
  fs::remove_all(out);
}

namespace {

// Every floating-point dataset of an output file: its values and shape.
struct Dataset {
  std::string name;
  std::vector<double> values;
  hsize_t rows = 0, cols = 1;
};

herr_t collect(hid_t loc, const char* name, const H5O_info_t* info, void* op) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  const hid_t ds = H5Dopen2(loc, name, H5P_DEFAULT);
  const hid_t type = H5Dget_type(ds);
  if (H5Tget_class(type) == H5T_FLOAT) {
    Dataset d;
    d.name = name;
    const hid_t space = H5Dget_space(ds);
    hsize_t dims[2] = {0, 1};
    const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
    d.rows = rank > 0 ? dims[0] : 1;
    d.cols = rank > 1 ? dims[1] : 1;
    d.values.resize(static_cast<size_t>(d.rows * d.cols));
    if (!d.values.empty()) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data());
    H5Sclose(space);
    static_cast<std::vector<Dataset>*>(op)->push_back(std::move(d));
  }
  H5Tclose(type);
  H5Dclose(ds);
  return 0;
}

/// Non-finite values of an output file that the format does not define (docs/formats.md: NaN only
/// pads support polygons past their vertex count, and marks the ZMP distance of an unsupported step).
std::vector<std::string> undefinedNonFinite(const fs::path& h5) {
  std::vector<std::string> bad;
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {"cannot open " + h5.string()};
  std::vector<Dataset> sets;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &sets, H5O_INFO_BASIC);
  H5Fclose(f);
  std::map<std::string, const Dataset*> by;
  for (const Dataset& d : sets) by[d.name] = &d;
  auto flag = [&](const char* name, hsize_t r) { return by.count(name) ? by[name]->values[r] : 0.0; };
  for (const Dataset& d : sets) {
    for (hsize_t r = 0; r < d.rows; ++r)
      for (hsize_t c = 0; c < d.cols; ++c) {
        const double x = d.values[static_cast<size_t>(r * d.cols + c)];
        if (std::isfinite(x)) continue;
        bool defined = false;
        if (std::isnan(x)) {
          if (d.name == "support/polygon") defined = static_cast<double>(c) >= 2 * flag("support/polygon_count", r);
          if (d.name == "support/shrunk") defined = static_cast<double>(c) >= 2 * flag("support/shrunk_count", r);
          if (d.name == "zmp/reference_distance") defined = flag("zmp/reference_supported", r) < 0.5;
          if (d.name == "zmp/output_distance") defined = flag("status/flight", r) > 0.5;
        }
        if (!defined)
          bad.push_back(h5.filename().string() + ": " + d.name + "[" + std::to_string(r) + "," + std::to_string(c) +
                        "] = " + std::to_string(x));
        if (bad.size() > 20) return bad;
      }
  }
  if (sets.size() < 39)  // every numeric dataset of docs/formats.md
    bad.push_back(h5.filename().string() + ": only " + std::to_string(sets.size()) + " float datasets");
  return bad;
}

// The first `frames` frames of an AMC clip.
void trimAmc(const std::string& src, const fs::path& dst, int frames) {
  std::ifstream in(src);
  std::ofstream out(dst);
  std::string line;
  int seen = 0;
  while (std::getline(in, line)) {
    const bool number = !line.empty() && line.find_first_not_of("0123456789\r") == std::string::npos;
    if (number && ++seen > frames) break;
    out << line << "\n";
  }
}

}  // namespace

// The whole corpus through `mrac batch` (first seconds of each clip), then every float dataset of
// every HDF5 output, the CSV and the report scanned for NaN and Inf the format does not define.
TEST(Cli, CorpusBatchOutputsHoldNoUndefinedNaNOrInf) {
  MRAC_REQUIRE_CORPUS(corpus);
  const fs::path in = tempDir("nan_in"), out = tempDir("nan_out");
  constexpr int kFrames = 120 * 12;  // 12 s of the 120 Hz CMU clips, as the corpus pipeline test
  int clips = 0;
  for (const auto& e : fs::recursive_directory_iterator(corpus + "/mocap")) {
    const std::string ext = e.path().extension().string();
    const std::string name = e.path().filename().string();
    if (ext == ".bvh") {
      std::ifstream head(e.path());
      std::string line;
      int declared = 0;
      while (std::getline(head, line))
        if (line.rfind("Frames:", 0) == 0) {
          declared = std::atoi(line.c_str() + 7);
          break;
        }
      if (declared <= kFrames) fs::copy_file(e.path(), in / name);  // the Bandai clips (2-9 s) and 02_01
      else trimBvh(e.path().string(), in / name, kFrames);
      ++clips;
    } else if (ext == ".amc") {
      const fs::path sub = in / e.path().stem();
      fs::create_directories(sub);
      trimAmc(e.path().string(), sub / name, kFrames);
      const std::string subject = name.substr(0, name.find_first_of("_-"));
      for (const auto& a : fs::directory_iterator(e.path().parent_path()))
        if (a.path().extension() == ".asf" && a.path().filename().string().rfind(subject + "-", 0) == 0)
          fs::copy_file(a.path(), sub / a.path().filename());
      ++clips;
    }
  }
  ASSERT_GE(clips, 11);
  std::string log;
  const int rc = runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log);
  EXPECT_EQ(rc, 0) << log;
  int scanned = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string p = e.path().string();
    if (e.path().extension() == ".h5") {
      ++scanned;
      for (const std::string& b : undefinedNonFinite(e.path())) ADD_FAILURE() << b;
    } else if (p.size() > 10 && p.substr(p.size() - 10) == ".robot.csv") {
      const std::string t = fileText(e.path());
      for (const char* s : {"nan", "inf", "NaN", "Inf"}) EXPECT_EQ(t.find(s), std::string::npos) << p << " holds " << s;
    } else if (p.size() > 12 && p.substr(p.size() - 12) == ".report.json") {
      const json j = readJson(e.path());
      EXPECT_TRUE(j["finite"].get<bool>()) << p;
      EXPECT_EQ(j.dump().find("null"), std::string::npos) << p << " holds a null (a NaN written as JSON)";
    }
  }
  EXPECT_EQ(scanned, clips) << log;
  fs::remove_all(in);
  fs::remove_all(out);
}

// A clip whose file name is not UTF-8 (a Latin-1 library): the JSON outputs record the name with the
// bad bytes replaced, instead of the JSON writer throwing and the clip failing.
TEST(Cli, ClipNameThatIsNotUtf8) {
  const fs::path dir = tempDir("latin1");
  const std::string name = "caf\xe9";
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / (name + ".bvh"), 120);
  std::string log;
  ASSERT_EQ(runMrac("batch " + dir.string() + " -o " + (dir / "out").string(), &log), 0) << log;
  expectCompleteOutputs(dir / "out", name);
  EXPECT_NO_THROW(readJson(dir / "out" / (name + ".report.json")));
  EXPECT_NO_THROW(readJson(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST(Cli, ReportSnapshots) {
  // mrac report --figures writes the robot snapshots with the default or the chosen times, into the
  // page too; a time outside the clip or a malformed list is a usage error that rewrites nothing.
  const fs::path out = tempDir("snapshots");
  std::string log;
  ASSERT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh -o " + out.string(), &log), 0) << log;
  const std::string h5 = (out / "demo_reach_wave.h5").string();
  auto text = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  EXPECT_NE(text(out / "demo_reach_wave.html").find("id=\"snapshots\""), std::string::npos) << "mrac run's page";
  {  // mrac run's page marks the lead-in and the clip's last frame (1320 frames at 120 Hz) on its time plots
    const std::string page = text(out / "demo_reach_wave.html");
    EXPECT_NE(page.find("<rect class=\"shade lead-in\""), std::string::npos);
    const std::string mark = "<line class=\"mark end\" data-t=\"";
    const size_t at = page.find(mark);
    ASSERT_NE(at, std::string::npos) << "the clip's end is not marked";
    const double lead_in = mrac::formats::readClipOutput(h5).result.lead_in;
    EXPECT_GT(lead_in, 0.0);
    EXPECT_NEAR(std::stod(page.substr(at + mark.size())), lead_in + 1319 / 120.0, 1e-3);
  }
  ASSERT_EQ(runMrac("report " + h5 + " --figures " + (out / "fig").string(), &log), 0) << log;
  const std::string by_default = text(out / "fig" / "demo_reach_wave.snapshots.svg");
  EXPECT_EQ(by_default.rfind("<?xml", 0), 0u);
  EXPECT_NE(by_default.find("data-which=\"reference\""), std::string::npos);
  ASSERT_EQ(runMrac("report " + h5 + " --figures " + (out / "fig").string() + " --snapshots 2:4:3", &log), 0) << log;
  const std::string chosen = text(out / "fig" / "demo_reach_wave.snapshots.svg");
  for (const char* t : {"data-t=\"2.0000\"", "data-t=\"3.0000\"", "data-t=\"4.0000\""}) {
    EXPECT_NE(chosen.find(t), std::string::npos) << t;
    EXPECT_NE(text(out / "demo_reach_wave.html").find(t), std::string::npos) << "the page: " << t;
  }
  ASSERT_EQ(runMrac("report " + h5 + " --snapshots 1,2.5", &log), 0) << log;
  EXPECT_NE(text(out / "demo_reach_wave.html").find("data-t=\"2.5000\""), std::string::npos);
  // Errors.
  const auto before = fs::last_write_time(out / "demo_reach_wave.report.json");
  EXPECT_EQ(runMrac("report " + h5 + " --snapshots 1,x", &log), 2);
  EXPECT_NE(log.find("\"x\" is not a number"), std::string::npos) << log;
  EXPECT_EQ(runMrac("report " + h5 + " --snapshots 1000", &log), 2);
  EXPECT_NE(log.find("snapshot time 1000.000 s is outside the clip"), std::string::npos) << log;
  EXPECT_NE(log.find("demo_reach_wave.h5"), std::string::npos) << log;
  EXPECT_EQ(fs::last_write_time(out / "demo_reach_wave.report.json"), before) << "nothing rewritten";
  fs::remove_all(out);
}

// A clip on which the filter loses balance keeps its verdict when the report is regenerated (issue 13:
// `mrac report` and `mrac verify` rebuilt it from the tables, which end at the lost step, and CMU 14_07
// on ASIMO turned from infeasible into feasible after filtering). The Bandai punch as a whole-body
// motion loses balance at 2.2 s.
TEST(Cli, ReportKeepsALostBalanceVerdict) {
  MRAC_REQUIRE_CORPUS(corpus);
  const fs::path out = tempDir("lost");
  std::string log;
  const std::string clip = corpus + "/mocap/bandai/dataset-1_punch_normal_001.bvh";
  ASSERT_EQ(runMrac("run " + clip + " --tasks whole-body -o " + out.string(), &log), 5) << log;
  const fs::path report = out / "dataset-1_punch_normal_001.report.json";
  const json before = readJson(report);
  ASSERT_TRUE(before["lost"]["lost"].get<bool>()) << before.dump(2);
  ASSERT_EQ(runMrac("report " + (out / "dataset-1_punch_normal_001.h5").string(), &log), 5) << log;
  const json after = readJson(report);
  for (const char* k : {"verdict", "lost", "reference", "reasons", "tasks", "timing_s", "input", "usable_until_s", "trajectory"})
    EXPECT_EQ(after[k], before[k]) << k;
  // The trajectory handed out is brought to rest before the loss, and its CSV says so (issue 13).
  EXPECT_TRUE(before["trajectory"]["stopped"].get<bool>()) << before.dump(2);
  EXPECT_TRUE(before["trajectory"]["ends_at_rest"].get<bool>()) << before.dump(2);
  EXPECT_LT(before["usable_until_s"].get<double>(), before["lost"]["at_s"].get<double>());
  const std::string csv = fileText(out / "dataset-1_punch_normal_001.robot.csv");
  EXPECT_NE(csv.find("# status: stopped"), std::string::npos) << csv.substr(0, 600);
  EXPECT_NE(csv.find("# usable_until_s: "), std::string::npos);
  fs::remove_all(out);
}

// A margin the robot's feet cannot take (half the sole or more) is a usage error before any work.
TEST(Cli, MarginOfHalfTheFootIsAUsageError) {
  const fs::path out = tempDir("margin");
  std::string log;
  EXPECT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --margin 0.1 -o " + out.string(), &log), 2) << log;
  EXPECT_NE(log.find("support_margin"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "demo_reach_wave.h5"));
  EXPECT_EQ(runMrac("batch " MRAC_DATA_DIR " --margin 0.1 -o " + out.string(), &log), 2) << log;
  fs::remove_all(out);
}
