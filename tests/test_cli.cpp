// The built `mrac` binary end to end: run on the demo clip and on corpus clips, batch with bad clips
// among good ones, batch killed mid-way and resumed, report regeneration. Outputs are opened with the
// HDF5 library.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <hdf5.h>

#include "batch_compare.hpp"
#include "fuzz/h5_mutate.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"
#include "mrac/mocap/retarget.hpp"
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

using mrac::test::fileText;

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

// --version: the version, the commit built from, the compiler, and the optional parts with versions.
TEST(Cli, VersionNamesTheCommitAndTheOptionalParts) {
  std::string log;
  ASSERT_EQ(runMrac("--version", &log), 0) << log;
  EXPECT_NE(log.find("mrac " MRAC_VERSION " (commit "), std::string::npos) << log;
  EXPECT_EQ(log.find("(commit )"), std::string::npos) << log;  // a commit, or "unknown" outside a checkout
  for (const char* part : {"built with ", "Eigen 3.", "HDF5 1.", "Ipopt 3."})
    EXPECT_NE(log.find(part), std::string::npos) << part << "\n" << log;
#if MRAC_TEST_WITH_MUJOCO
  EXPECT_NE(log.find("MuJoCo 2."), std::string::npos) << log;
#else
  EXPECT_NE(log.find("without MuJoCo"), std::string::npos) << log;
#endif
  // Run from the build tree, the bundled robots are the source tree's (tests/install_check.sh: installed).
  EXPECT_NE(log.find("models and data in " MRAC_SOURCE_DIR " ("), std::string::npos) << log;
}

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
  // No trajectory JSON unless asked (it was half of the disk use), and the CSV header names the URDF joints.
  EXPECT_FALSE(fs::exists(out / "demo_reach_wave.trajectory.json"));
  // Its comment lines give the units, the status and usable_until_s; it starts and ends at rest.
  std::ifstream csv(out / "demo_reach_wave.robot.csv");
  std::string header, comments;
  while (std::getline(csv, header) && header.rfind("#", 0) == 0) comments += header + "\n";
  EXPECT_EQ(header.rfind("time,", 0), 0u);
  EXPECT_NE(header.find("r_knee"), std::string::npos);
  EXPECT_NE(comments.find("# units: time s; joint positions rad"), std::string::npos) << comments;
  EXPECT_NE(comments.find("# status: complete"), std::string::npos) << comments;
  EXPECT_NE(comments.find("# verdict: " + rep["verdict"].get<std::string>()), std::string::npos) << comments;
  EXPECT_NE(comments.find("# usable_until_s: " + std::to_string(rep["usable_until_s"].get<double>()).substr(0, 4)),
            std::string::npos)
      << comments;
  EXPECT_TRUE(rep["trajectory"]["ends_at_rest"].get<bool>()) << rep.dump(2);
  EXPECT_LT(rep["trajectory"]["start_speed"].get<double>(), 1e-2) << rep.dump(2);
  // mrac report regenerates the same verdict.
  ASSERT_EQ(runMrac("report " + (out / "demo_reach_wave.h5").string(), &log), rep["verdict"] == "infeasible" ? 5 : 0)
      << log;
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
  EXPECT_DOUBLE_EQ(rep["input"]["parameters"]["rate"].get<double>(), 100.0);  // from the file
  EXPECT_DOUBLE_EQ(rep["input"]["parameters"]["margin"].get<double>(), 0.01);  // the flag wins
  EXPECT_DOUBLE_EQ(rep["rate_hz"].get<double>(), 100.0);
  {
    std::ofstream p(out / "bad.json");
    p << R"({"rate": 100, "no_such_parameter": 1})";
  }
  EXPECT_EQ(runMrac("run " + (out / "short.bvh").string() + " --params " + (out / "bad.json").string(), &log), 2);
  EXPECT_NE(log.find("no_such_parameter"), std::string::npos) << log;
  fs::remove_all(out);
}

// --skeleton-map (and "skeleton_map" in --params): a skeleton no table names retargets with it; the
// map's path and SHA-256 are in the recorded parameters, so a batch redoes its clips when it changes;
// a bad map is a bad input (exit 3) naming the file and the line; a map joint a clip lacks fails that clip.
TEST(Cli, SkeletonMapNamesASkeletonNoTableKnows) {
  const fs::path out = tempDir("skeleton_map");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "demo.bvh", 150);
  {  // the pelvis and the hands renamed
    std::string text = fileText(out / "demo.bvh");
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {"ROOT hip", "ROOT Becken"}, {"JOINT rHand", "JOINT HandR"}, {"JOINT lHand", "JOINT HandL"}}) {
      ASSERT_NE(text.find(from), std::string::npos) << from;
      text.replace(text.find(from), from.size(), to);
    }
    std::ofstream(out / "renamed.bvh") << text;
  }
  const std::string clip = (out / "renamed.bvh").string(), map = (out / "map.json").string();
  std::string log;
  EXPECT_EQ(runMrac("run " + clip + " -o " + (out / "none").string(), &log), 3) << log;
  EXPECT_NE(log.find("no skeleton joint for pelvis (hip), r_hand (rHand), l_hand (lHand)"), std::string::npos) << log;
  EXPECT_NE(log.find("r_hand: HandR, HandL"), std::string::npos) << log;  // the closest joints
  EXPECT_NE(log.find("--skeleton-map"), std::string::npos) << log;
  std::ofstream(map)
      << "{\n  \"pelvis\": \"Becken\",\n  \"r_hand\": [\"RightHand\", \"HandR\"],\n  \"l_hand\": \"HandL\"\n}\n";
  ASSERT_EQ(runMrac("run " + clip + " --skeleton-map " + map + " -o " + (out / "a").string(), &log), 0) << log;
  const json params = readJson(out / "a" / "renamed.report.json")["input"]["parameters"];
  EXPECT_EQ(params["skeleton_map"], map);
  EXPECT_EQ(params["skeleton_map_sha256"], mrac::formats::sha256File(map));
  // The same clip with its own names and no map: the same trajectory.
  ASSERT_EQ(runMrac("run " + (out / "demo.bvh").string() + " -o " + (out / "a").string(), &log), 0) << log;
  const auto a = mrac::formats::readClipOutput((out / "a" / "renamed.h5").string());
  const auto b = mrac::formats::readClipOutput((out / "a" / "demo.h5").string());
  ASSERT_EQ(a.result.q.rows(), b.result.q.rows());
  EXPECT_EQ(a.result.q.data, b.result.q.data);
  // From a parameter file.
  std::ofstream(out / "params.json") << "{\"skeleton_map\": \"" + map + "\"}";
  ASSERT_EQ(
      runMrac("run " + clip + " --params " + (out / "params.json").string() + " -o " + (out / "p").string(), &log), 0)
      << log;
  EXPECT_EQ(readJson(out / "p" / "renamed.report.json")["input"]["parameters"]["skeleton_map"], map);

  // Batch: up to date with the same map, redone when it changes.
  const fs::path in = out / "in";
  fs::create_directories(in);
  fs::copy_file(clip, in / "renamed.bvh");
  const std::string batch = "batch " + in.string() + " -o " + (out / "b").string() + " --skeleton-map " + map;
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  EXPECT_EQ(readJson(out / "b" / "summary.json")["counts"]["up_to_date"], 1) << log;
  std::ofstream(map) << "{\"pelvis\": \"Becken\", \"r_hand\": \"HandR\", \"l_hand\": \"HandL\"}";
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  EXPECT_EQ(readJson(out / "b" / "summary.json")["counts"]["done"], 1) << log;
  // A map joint the clip lacks: that clip fails, naming the map and the closest joints.
  std::ofstream(map) << "{\"pelvis\": \"Becken\",\n \"r_hand\": \"Hand_R\", \"l_hand\": \"HandL\"}";
  EXPECT_EQ(runMrac(batch, &log), 7) << log;
  EXPECT_NE(log.find(map + ":2: skeleton map: r_hand: joint 'Hand_R' is not in the skeleton of"), std::string::npos)
      << log;
  EXPECT_NE(log.find("its closest joints: HandR"), std::string::npos) << log;
  EXPECT_EQ(runMrac("run " + clip + " --skeleton-map " + map + " -o " + (out / "c").string(), &log), 3) << log;
  // Bad map files: exit 3 before any clip, with the file and the line.
  std::ofstream(map) << "{\n  \"pelvis\": \"Becken\",\n  \"torso\": \"chest\"\n}\n";
  EXPECT_EQ(runMrac("run " + clip + " --skeleton-map " + map + " -o " + (out / "c").string(), &log), 3) << log;
  EXPECT_NE(log.find(map + ":3: skeleton map: 'torso' is not a landmark"), std::string::npos) << log;
  EXPECT_EQ(runMrac(batch, &log), 3) << log;
  EXPECT_NE(log.find("'torso' is not a landmark"), std::string::npos) << log;
  std::ofstream(map) << "{\n  \"pelvis\": \"Becken\"\n  \"r_hand\": \"HandR\"\n}\n";
  EXPECT_EQ(runMrac("run " + clip + " --skeleton-map " + map + " -o " + (out / "c").string(), &log), 3) << log;
  EXPECT_NE(log.find(map + ":3: skeleton map: malformed JSON"), std::string::npos) << log;
  EXPECT_NE(log.find("at line 3, column "), std::string::npos) << log;
  EXPECT_EQ(runMrac("run " + clip + " --skeleton-map " + (out / "missing.json").string(), &log), 3) << log;
  EXPECT_NE(log.find("missing.json: cannot read the skeleton map"), std::string::npos) << log;
  // inspect shows each landmark's joint.
  std::ofstream(map) << "{\"pelvis\": \"Becken\", \"r_hand\": \"HandR\", \"l_hand\": \"HandL\"}";
  ASSERT_EQ(runMrac("inspect " + clip + " --skeleton-map " + map, &log), 0) << log;
  EXPECT_NE(log.find("cgspeed-daz+skeleton-map naming"), std::string::npos) << log;
  EXPECT_NE(log.find("pelvis=Becken, chest=chest"), std::string::npos) << log;
  fs::remove_all(out);
}

// mrac formats: every input format with what it needs, every naming table with its joints.
TEST(Cli, FormatsListsTheInputFormatsAndTheNamingTables) {
  std::string log;
  ASSERT_EQ(runMrac("formats", &log), 0) << log;
  for (const char* s : {".bvh", ".amc", ".c3d", "BVH", "ASF/AMC", "C3D", "--asf", "--amc-rate", "--skeleton-map"})
    EXPECT_NE(log.find(s), std::string::npos) << s << "\n" << log;
  for (const mrac::SkeletonNaming& t : mrac::skeletonNamings())
    EXPECT_NE(log.find(t.name), std::string::npos) << t.name;
  EXPECT_NE(log.find("pelvis=mixamorig:Hips chest=mixamorig:Spine2"), std::string::npos) << log;
  EXPECT_NE(log.find("pelvis=Hips chest=Spine2 head=Head r_shoulder=RightArm"), std::string::npos) << log;  // lafan1
  EXPECT_NE(log.find("landmarks (the keys of a skeleton map"), std::string::npos) << log;
}

TEST(Cli, BadClipGetsAClearError) {
  const fs::path out = tempDir("bad");
  {
    std::ofstream b(out / "broken.bvh");
    b << "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
         "Yrotation\n"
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
  const json summary = readJson(out / "summary.json")["clips"];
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
  for (int k = 0; k < 6; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 300);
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
  // The standing support, the task frames and the closest capsule pairs (issue 14: a config's traps).
  EXPECT_NE(log.find("support      4 vertices, x -0.090 to 0.130, y -0.138 to 0.138 m"), std::string::npos) << log;
  EXPECT_NE(log.find("task frames  chest      chest_frame"), std::string::npos) << log;
  EXPECT_NE(log.find("closest        3.50 cm  r_foot – l_foot"), std::string::npos) << log;
  EXPECT_EQ(log.find("under the IK's collision margin"), std::string::npos) << log;
  {  // A capsule 2 cm fatter: its pair is under the 2 cm margin, and inspect says so.
    const fs::path dir = tempDir("inspect_capsules") / "fat";
    fs::create_directories(dir);
    std::string cfg = fileText(MRAC_MODELS_DIR "/asimo/asimo.json");
    const std::string from =
        "{\"link\": \"r_foot\", \"p0\": [-0.05, 0.02, -0.04], \"p1\": [0.09, 0.02, -0.04], \"radius\": 0.04}";
    ASSERT_NE(cfg.find(from), std::string::npos);
    cfg.replace(cfg.find(from), from.size(),
                "{\"link\": \"r_foot\", \"p0\": [-0.05, 0.02, -0.04], \"p1\": [0.09, 0.02, -0.04], \"radius\": 0.06}");
    std::ofstream(dir / "fat.json") << cfg;
    fs::copy_file(MRAC_MODELS_DIR "/asimo/asimo.urdf", dir / "asimo.urdf");
    ASSERT_EQ(runMrac("inspect " + dir.string(), &log), 0) << log;
    EXPECT_NE(log.find("closest        1.50 cm  r_foot – l_foot  (under the IK's collision margin"), std::string::npos)
        << log;
    fs::remove_all(dir.parent_path());
  }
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
  EXPECT_EQ(
      runMrac("run " + corpus + "/mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh -o " + out.string(), &log), 0)
      << log;
  expectCompleteOutputs(out, "dataset-2_wave-right-hand_normal_001");
  const int rc = runMrac("run " + corpus + "/mocap/cmu-asfamc/07_05-walk.amc -o " + out.string(), &log);
  EXPECT_TRUE(rc == 0 || rc == 5) << log;  // 5: infeasible, with the reason in the report
  expectCompleteOutputs(out, "07_05-walk");
  const json rep = readJson(out / "07_05-walk.report.json");
  EXPECT_FALSE(rep["reasons"].empty());
  EXPECT_TRUE(rep["finite"].get<bool>());
  fs::remove_all(out);
}

// Every dataset (values or strings) and every attribute of an output file as text, by name
// ("q", "feet/left/force", "q@columns", "@rate" for the root).
std::string attributeText(hid_t a) {
  const hid_t t = H5Aget_type(a);
  std::string out;
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {
    char* v = nullptr;
    if (H5Aread(a, t, &v) >= 0 && v) out = v;
    if (v) H5free_memory(v);
  } else {
    double x = 0;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &x) >= 0) out = std::to_string(x);
  }
  H5Tclose(t);
  return out;
}
herr_t collectAttribute(hid_t loc, const char* name, const H5A_info_t*, void* op) {
  auto& m = *static_cast<std::pair<std::string, std::map<std::string, std::string>*>*>(op);
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  (*m.second)[m.first + "@" + name] = attributeText(a);
  H5Aclose(a);
  return 0;
}
herr_t collectObject(hid_t loc, const char* name, const H5O_info_t* info, void* op) {
  auto* all = static_cast<std::map<std::string, std::string>*>(op);
  const std::string n = std::string(name) == "." ? "" : name;
  const hid_t o = H5Oopen(loc, name, H5P_DEFAULT);
  std::pair<std::string, std::map<std::string, std::string>*> ctx{n, all};
  H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, collectAttribute, &ctx);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t t = H5Dget_type(o), s = H5Dget_space(o);
    const hssize_t count = H5Sget_simple_extent_npoints(s);
    std::string text = "n=" + std::to_string(count) + ":";
    if (H5Tget_class(t) == H5T_STRING) {
      std::vector<char*> p(static_cast<size_t>(count));
      if (count > 0 && H5Dread(o, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) >= 0)
        for (char* x : p) text += std::string(x ? x : "") + ",";
      if (count > 0) H5Dvlen_reclaim(t, s, H5P_DEFAULT, p.data());
    } else {
      std::vector<double> v(static_cast<size_t>(count));
      if (count > 0) H5Dread(o, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      char b[32];
      for (double x : v) std::snprintf(b, sizeof b, "%.17g,", x), text += b;
    }
    H5Sclose(s);
    H5Tclose(t);
    (*all)[n] = text;
  }
  H5Oclose(o);
  return 0;
}
std::map<std::string, std::string> fileContents(const fs::path& h5) {
  std::map<std::string, std::string> all;
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return all;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collectObject, &all, H5O_INFO_BASIC);
  H5Fclose(f);
  return all;
}

TEST(Cli, VerifyReplaysInMujocoAndKeepsTheRestOfTheFile) {
  const fs::path out = tempDir("verify");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 480);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " -o " + out.string(), &log), 0) << log;
  const mrac::formats::ClipFile before = mrac::formats::readClipOutput((out / "short.h5").string());
  EXPECT_FALSE(before.verification.has_value());
  ASSERT_EQ(before.result.reference_q.rows(), before.result.steps());  // the reference is recorded
  const std::map<std::string, std::string> contents = fileContents(out / "short.h5");
  ASSERT_GT(contents.size(), 60u);

  ASSERT_EQ(runMrac("verify " + (out / "short.h5").string(), &log), 0) << log;
  // Every dataset and attribute but verify/ and the report kept bit for bit (docs/cli.md); the root
  // joint_names was emptied once (34 -> 0 entries).
  const std::map<std::string, std::string> now = fileContents(out / "short.h5");
  for (const auto& [name, text] : contents) {
    if (name == "@report") continue;
    ASSERT_TRUE(now.count(name)) << name << " lost";
    EXPECT_EQ(now.at(name), text) << name << " changed";
  }
  for (const auto& [name, text] : now)
    EXPECT_TRUE(contents.count(name) || name.rfind("verify", 0) == 0) << name << " added outside verify/";
  EXPECT_EQ(now.at("joint_names"), contents.at("joint_names"));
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
  EXPECT_NE(log.find(fs::absolute(MRAC_MODELS_DIR "/asimo/asimo.json").lexically_normal().string()), std::string::npos)
      << log;
  fs::remove_all(out);
}

// robot.csv with the optional columns: efforts (the output torques) and the base pose, in the order the
// header names them.
TEST(Cli, RobotCsvWithEffortsAndTheBasePose) {
  const fs::path out = tempDir("csvcols");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  std::string log;
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " --csv-effort --csv-base -o " + out.string(), &log), 0)
      << log;
  std::ifstream csv(out / "short.robot.csv");
  std::string header, row;
  while (std::getline(csv, header) && header.rfind("#", 0) == 0) {}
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
  EXPECT_GT(std::stod(r[1 + 3 * nj + 2]), 0.3);  // the pelvis above the floor
  double effort = 0;
  for (size_t j = 0; j < nj; ++j) effort = std::max(effort, std::abs(std::stod(r[1 + 2 * nj + j])));
  EXPECT_GT(effort, 1.0);  // the legs carry the robot
  fs::remove_all(out);
}

// A feasible clip whose replay falls has its own exit code (6), distinct from "infeasible" (5), in run
// --verify and in verify. The legs' PD at 0.1 Hz (the lowest accepted) cannot hold the robot up: the simulation falls.
TEST(Cli, AReplayThatFallsIsExit6NotInfeasible) {
  const fs::path out = tempDir("replayfalls");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 240);
  std::string log;
  ASSERT_EQ(
      runMrac("run " + (out / "short.bvh").string() + " --verify --pd-leg-bandwidth 0.1 -o " + out.string(), &log), 6)
      << log;
  const json rep = readJson(out / "short.report.json");
  EXPECT_NE(rep["verdict"], "infeasible") << rep.dump(2);
  EXPECT_NE(rep["verify"]["filtered"]["verdict"], "stands") << rep.dump(2);
  EXPECT_EQ(runMrac("verify " + (out / "short.h5").string() + " --pd-leg-bandwidth 0.1", &log), 6) << log;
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
  {  // the summary held: a range-for over a member of a temporary would read freed memory
    const json summary_1 = readJson(out / "summary.json");
    for (const auto& r : summary_1["clips"]) EXPECT_EQ(r["sim_verdict"], "stands") << r.dump();
  }
  // Up to date on a second run, the simulation verdict kept in the summary.
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --verify", &log), 0) << log;
  EXPECT_NE(log.find("2 up to date"), std::string::npos) << log;
  {  // the summary held: a range-for over a member of a temporary would read freed memory
    const json summary_2 = readJson(out / "summary.json");
    for (const auto& r : summary_2["clips"]) EXPECT_EQ(r["sim_verdict"], "stands") << r.dump();
  }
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
    for (const auto& e : fs::directory_iterator(out))
      temporaries += e.path().string().find(".tmp-") != std::string::npos;
    std::printf("kill %d after %.3f s: %d of %d clips finished, %d temporaries\n", kills, delay, finished, kClips,
                temporaries);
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
      if (declared <= kFrames)
        fs::copy_file(e.path(), in / name);  // the Bandai clips (2-9 s) and 02_01
      else
        trimBvh(e.path().string(), in / name, kFrames);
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
      // The values (the rows below the '#' header, whose verdict may say "infeasible"): none nan or inf.
      std::istringstream rows(fileText(e.path()));
      for (std::string line; std::getline(rows, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream cells(line);
        for (std::string c; std::getline(cells, c, ',');) {
          std::string low;
          for (char ch : c) low += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
          EXPECT_TRUE(low.find("nan") == std::string::npos && low.find("inf") == std::string::npos)
              << p << " holds " << c;
        }
      }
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
  EXPECT_EQ(runMrac("report " + h5 + " --snapshots 0:1:1000", &log), 2);  // bounded, with the reason and the range
  EXPECT_NE(log.find("N = 1000 is above 200: each snapshot is a panel"), std::string::npos) << log;
  EXPECT_NE(log.find("(accepted: 1 to 200)"), std::string::npos) << log;
  {
    std::string many = "1";
    for (int k = 0; k < 300; ++k) many += ",1";
    EXPECT_EQ(runMrac("report " + h5 + " --snapshots " + many, &log), 2);
    EXPECT_NE(log.find("301 times, above 200"), std::string::npos) << log;
    EXPECT_LT(log.size(), 600u) << "the list is cut in the message: " << log;
  }
  EXPECT_EQ(runMrac("report " + h5 + " --snapshots 1000", &log), 2);
  EXPECT_NE(log.find("snapshot time 1000.000 s is outside the clip"), std::string::npos) << log;
  EXPECT_NE(log.find("demo_reach_wave.h5"), std::string::npos) << log;
  EXPECT_EQ(fs::last_write_time(out / "demo_reach_wave.report.json"), before) << "nothing rewritten";
  fs::remove_all(out);
}

// A clip on which the filter loses balance keeps its verdict when the report is regenerated (issue 13:
// `mrac report` and `mrac verify` rebuilt it from the tables, which end at the lost step, and CMU 14_07
// on ASIMO turned from infeasible into feasible after filtering). The Bandai punch as a whole-body
// motion loses balance at 2.2 s, with the torso preview too; on TALOS in upper-body mode the filter
// without the preview loses it (with it the clip is balanced, torque-limited).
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
  for (const char* k : {"verdict", "lost", "reference", "reasons", "tasks", "timing_s", "input", "usable_until_s",
                        "trajectory", "limit_use", "playback", "preview"})
    EXPECT_EQ(after[k], before[k]) << k;
  // The trajectory handed out is brought to rest before the loss, and its CSV says so (issue 13).
  EXPECT_TRUE(before["trajectory"]["stopped"].get<bool>()) << before.dump(2);
  EXPECT_TRUE(before["trajectory"]["ends_at_rest"].get<bool>()) << before.dump(2);
  EXPECT_LT(before["usable_until_s"].get<double>(), before["lost"]["at_s"].get<double>());
  const std::string csv = fileText(out / "dataset-1_punch_normal_001.robot.csv");
  EXPECT_NE(csv.find("# status: stopped"), std::string::npos) << csv.substr(0, 600);
  EXPECT_NE(csv.find("# usable_until_s: "), std::string::npos);
  // On TALOS in upper-body mode the reference itself needs more than the arms' torque limits, past the
  // lost step too (not in the tables): the reason naming them, and each joint's figure, are kept.
  const fs::path talos = out / "talos";
  ASSERT_EQ(runMrac("run " + clip + " --robot talos --tasks upper-body --preview off -o " + talos.string(), &log), 5)
      << log;
  const fs::path treport = talos / "dataset-1_punch_normal_001.report.json";
  const json tb = readJson(treport);
  bool named = false;
  for (const json& why : tb["reasons"]) named |= why.get<std::string>().rfind("the reference itself", 0) == 0;
  EXPECT_TRUE(named) << tb["reasons"].dump(2);
  ASSERT_EQ(runMrac("report " + (talos / "dataset-1_punch_normal_001.h5").string(), &log), 5) << log;
  const json ta = readJson(treport);
  for (const char* k : {"verdict", "lost", "reference", "reasons", "limit_use"}) EXPECT_EQ(ta[k], tb[k]) << k;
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

// ---- Batch summaries, the output folder, links and special files (issues 13 and 18) ----------------

namespace {

// `command` through the shell (for ulimit, trap, timeout), its output in `output`: test_util.hpp.
using mrac::test::shell;

// RFC 4180 (test_util.hpp), its malformations a test failure.
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::string problem;
  auto rows = mrac::test::csvRows(text, &problem);
  EXPECT_TRUE(problem.empty()) << problem;
  return rows;
}

std::map<std::string, std::string> csvRow(const std::vector<std::string>& header, const std::vector<std::string>& row) {
  std::map<std::string, std::string> m;
  for (size_t k = 0; k < header.size() && k < row.size(); ++k) m[header[k]] = row[k];
  return m;
}

std::string lastLine(const std::string& log) {
  std::string s = log;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  const size_t nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

// A PID that no process has: a child that has exited and been reaped.
pid_t deadPid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

}  // namespace

// A resumed batch (every clip up to date) writes the same rows as the run that processed the clips:
// the verdicts, metrics and reasons come from each clip's report, not blanks and "up to date".
TEST(Cli, ResumedBatchSummaryKeepsEachClipsMetricsAndReasons) {
  const fs::path in = tempDir("resume_in"), out = tempDir("resume_out");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "a.bvh", 200);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "b.bvh", 150);
  std::string log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log), 0) << log;
  const json first = readJson(out / "summary.json");
  const auto first_csv = parseCsv(fileText(out / "summary.csv"));
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string(), &log), 0) << log;
  EXPECT_NE(log.find("2 up to date"), std::string::npos) << log;
  const json second = readJson(out / "summary.json");
  const auto second_csv = parseCsv(fileText(out / "summary.csv"));
  ASSERT_EQ(first["clips"].size(), 2u);
  ASSERT_EQ(second["clips"].size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    json a = first["clips"][k], b = second["clips"][k];
    EXPECT_EQ(a["status"], "done");
    EXPECT_EQ(b["status"], "skipped");
    const json report = readJson(out / (a["name"].get<std::string>() + ".report.json"));
    EXPECT_EQ(b["summary"], report["reasons"][0]) << b.dump();
    EXPECT_EQ(b["verdict"], report["verdict"]);
    EXPECT_GT(b["steps"].get<int>(), 0);
    EXPECT_GT(b["peak_torque_use"].get<double>(), 0.0);
    for (json* r : {&a, &b}) r->erase("status"), r->erase("seconds");
    EXPECT_EQ(a, b) << "the resumed row differs";
  }
  ASSERT_EQ(first_csv.size(), 3u);
  ASSERT_EQ(second_csv.size(), 3u);
  for (size_t k = 1; k < 3; ++k) {
    auto a = csvRow(first_csv[0], first_csv[k]), b = csvRow(second_csv[0], second_csv[k]);
    EXPECT_EQ(b["status"], "skipped");
    for (auto* r : {&a, &b}) r->erase("status"), r->erase("seconds");
    EXPECT_EQ(a, b) << "the resumed CSV row differs";
  }
  // The index page gives each clip's reason, not "up to date".
  const std::string index = fileText(out / "index.html");
  EXPECT_EQ(index.find("up to date"), std::string::npos) << index;
  EXPECT_NE(index.find(second["clips"][0]["summary"].get<std::string>()), std::string::npos) << index;
  fs::remove_all(in);
  fs::remove_all(out);
}

// summary.json: a header (robot, parameters, version, counts per verdict), the same fields per clip as
// the CSV; the CSV is RFC 4180 for names with a comma, a quote or a line break; the index links are
// URL-encoded; files that are not clips are counted and listed; the last line of the log counts verdicts.
TEST(Cli, BatchSummaryHeaderQuotingAndSkippedFiles) {
  const fs::path in = tempDir("summary_in"), out = tempDir("summary_out");
  const std::vector<std::string> names = {"plain", "we,ird \"quoted\"", "two\nlines", "per%cent#hash?"};
  for (const auto& n : names) trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / (n + ".bvh"), 150);
  std::ofstream(in / "scene.fbx") << "not a clip";
  std::ofstream(in / "notes.txt") << "not a clip";
  std::string log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --jobs 2", &log), 0) << log;
  const json summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["robot"], "asimo");
  EXPECT_EQ(summary["mrac_version"], readJson(out / "plain.report.json")["mrac_version"]);
  EXPECT_DOUBLE_EQ(summary["parameters"]["rate"].get<double>(), 200.0);
  EXPECT_EQ(summary["parameters_sha256"].get<std::string>().size(), 64u);
  const json& counts = summary["counts"];
  EXPECT_EQ(counts["clips"], 4);
  EXPECT_EQ(counts["done"], 4);
  EXPECT_EQ(counts["skipped_files"], 2);
  int by_verdict = 0;
  for (const auto& [v, n] : counts["verdicts"].items()) by_verdict += n.get<int>();
  EXPECT_EQ(by_verdict, 4) << counts.dump();
  ASSERT_EQ(summary["skipped_files"].size(), 2u);
  EXPECT_NE(summary["skipped_files"][0]["path"].get<std::string>().find("notes.txt"), std::string::npos)
      << summary["skipped_files"];
  EXPECT_NE(summary["skipped_files"][1]["path"].get<std::string>().find("scene.fbx"), std::string::npos)
      << summary["skipped_files"];
  EXPECT_NE(log.find("scene.fbx"), std::string::npos) << log;
  // The log names every skipped file with its reason (the first 20).
  for (const char* f : {"notes.txt", "scene.fbx"})
    EXPECT_NE(log.find("  skipped: " + (in / f).string() + ": not a clip (.bvh, .amc, .c3d, .npz: mrac formats)"),
              std::string::npos)
        << log;
  // The CSV: one header and one row per clip, each with the header's fields; the same names and
  // values as the JSON.
  const auto csv = parseCsv(fileText(out / "summary.csv"));
  ASSERT_EQ(csv.size(), 5u) << fileText(out / "summary.csv");
  for (const char* col : {"robot", "duration_s", "usable_s", "steps", "verdict", "summary"})
    EXPECT_NE(std::find(csv[0].begin(), csv[0].end(), col), csv[0].end()) << col;
  std::set<std::string> csv_names;
  for (size_t k = 1; k < csv.size(); ++k) {
    ASSERT_EQ(csv[k].size(), csv[0].size()) << "row " << k;
    const auto row = csvRow(csv[0], csv[k]);
    const json& j = summary["clips"][k - 1];
    csv_names.insert(row.at("name"));
    EXPECT_EQ(row.at("name"), j["name"].get<std::string>());
    EXPECT_EQ(row.at("clip"), j["clip"].get<std::string>());
    EXPECT_EQ(row.at("robot"), "asimo");
    EXPECT_NEAR(std::stod(row.at("duration_s")), 149.0 / 120, 1e-3) << "the clip's duration: 150 frames at 120 Hz";
    EXPECT_NEAR(std::stod(row.at("usable_s")), j["usable_s"].get<double>(), 1e-3);
    for (const auto& [key, value] : j.items()) EXPECT_TRUE(row.count(key)) << key << " is in the JSON, not in the CSV";
    EXPECT_EQ(row.size(), j.size()) << "the CSV and the JSON have different fields";
  }
  EXPECT_EQ(csv_names, (std::set<std::string>{"plain", "we,ird_\"quoted\"", "two\nlines", "per%cent#hash?"}));
  // Index links: percent-encoded, then HTML-escaped.
  const std::string index = fileText(out / "index.html");
  EXPECT_NE(index.find("href=\"we%2Cird_%22quoted%22.html\""), std::string::npos) << index;
  EXPECT_NE(index.find("href=\"per%25cent%23hash%3F.html\""), std::string::npos) << index;
  EXPECT_NE(index.find("href=\"two%0Alines.html\""), std::string::npos) << index;
  EXPECT_TRUE(fs::exists(out / "per%cent#hash?.html"));
  // The last line: counts per verdict and the skipped files.
  const std::string last = lastLine(log);
  EXPECT_NE(last.find("4 clips"), std::string::npos) << last;
  EXPECT_NE(last.find("infeasible"), std::string::npos) << last;
  EXPECT_NE(last.find("feasible as is"), std::string::npos) << last;
  EXPECT_NE(last.find("2 other files skipped"), std::string::npos) << last;
  // An output folder inside the input folder is not searched: its files are not listed as skipped.
  for (int run = 0; run < 2; ++run) {
    ASSERT_EQ(runMrac("batch " + in.string() + " -o " + (in / "o").string() + " --jobs 2", &log), 0) << log;
    EXPECT_EQ(readJson(in / "o" / "summary.json")["counts"]["skipped_files"], 2) << log;
  }
  fs::remove_all(in);
  fs::remove_all(out);
}

// One batch per output folder: a second is refused (the first goes on to the end); at start only
// temporaries of dead processes are removed, and a clip named like a temporary keeps its outputs.
TEST(Cli, SecondBatchOnAFolderIsRefusedAndOnlyDeadTemporariesAreRemoved) {
  const fs::path in = tempDir("lock_in"), out = tempDir("lock_out");
  for (int k = 0; k < 4; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 400);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "take.tmp-1.bvh", 120);
  std::string log;
  ASSERT_EQ(runMrac("batch " + (in / "take.tmp-1.bvh").string() + " -o " + out.string(), &log), 0) << log;
  expectCompleteOutputs(out, "take.tmp-1");
  const auto take_time = fs::last_write_time(out / "take.tmp-1.h5");
  // A dead process's temporary, and a live one's (this test's: as another `mrac run` writing here).
  const std::string dead = "old.h5.tmp-" + std::to_string(deadPid()),
                    live = "busy.h5.tmp-" + std::to_string(::getpid());
  std::ofstream(out / dead) << "partial";
  std::ofstream(out / live) << "in flight";

  const pid_t first = startBatch(in, out, 1);
  // Wait for the first batch to hold the folder (its lock file names its PID), then start a second.
  for (int i = 0; i < 400 && fileText(out / ".mrac-batch.lock") != std::to_string(first) + "\n"; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(fileText(out / ".mrac-batch.lock"), std::to_string(first) + "\n");
  const int second = runMrac("batch " + in.string() + " -o " + out.string(), &log);
  EXPECT_EQ(second, 4) << log;
  EXPECT_NE(log.find("another mrac batch (pid " + std::to_string(first) + ")"), std::string::npos) << log;
  int status = 0;
  waitpid(first, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the first batch was disturbed";
  for (int k = 0; k < 4; ++k) expectCompleteOutputs(out, "clip" + std::to_string(k));
  EXPECT_FALSE(fs::exists(out / dead)) << "a dead process's temporary is removed";
  EXPECT_TRUE(fs::exists(out / live)) << "a live process's temporary is left alone";
  expectCompleteOutputs(out, "take.tmp-1");
  EXPECT_EQ(fs::last_write_time(out / "take.tmp-1.h5"), take_time);
  {  // the summary held: a range-for over a member of a temporary would read freed memory
    const json summary_3 = readJson(out / "summary.json");
    for (const auto& r : summary_3["clips"]) EXPECT_NE(r["status"], "failed") << r.dump();
  }
  // Once the first has ended, the folder is free again.
  EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string(), &log), 0) << log;
  fs::remove(out / live);
  fs::remove_all(in);
  fs::remove_all(out);
}

// `mrac run` respects a batch's folder lock (it took none: issue 18): into a folder a batch holds it is
// refused at once, exit 4, naming the batch; it holds the lock shared while it works, so runs go on side
// by side and a batch is refused beside one. The lock is taken here as the batch and run take it
// (flock on OUT/.mrac-batch.lock, the batch's PID in the file), so no timing is involved.
TEST(Cli, RunRespectsTheBatchLockOfItsOutputFolder) {
  const fs::path dir = tempDir("run_lock"), out = dir / "out";
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / "a.bvh", 120);
  fs::create_directories(out);
  const std::string lock = (out / ".mrac-batch.lock").string();
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  const std::string run = "run " + (dir / "a.bvh").string() + " -o " + out.string();
  std::string log;
  {  // a batch holds the folder
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    const std::string pid = std::to_string(::getpid()) + "\n";
    ASSERT_EQ(::pwrite(fd, pid.data(), pid.size(), 0), static_cast<ssize_t>(pid.size()));
    EXPECT_EQ(runMrac(run, &log), 4) << log;
    EXPECT_NE(log.find(out.string() + ": another mrac batch (pid " + std::to_string(::getpid()) +
                       ") is writing to this output folder"),
              std::string::npos)
        << log;
    EXPECT_FALSE(fs::exists(out / "a.h5")) << "nothing written";
    EXPECT_EQ(runMrac("run " + (dir / "a.bvh").string() + " -o " + (out / "named.h5").string(), &log), 4)
        << log;  // -o NAME.h5 too
    ASSERT_EQ(::flock(fd, LOCK_UN), 0);
  }
  {  // a run holds it (shared): another run goes on, a batch is refused
    ASSERT_EQ(::flock(fd, LOCK_SH | LOCK_NB), 0);
    ASSERT_EQ(runMrac(run, &log), 0) << log;
    expectCompleteOutputs(out, "a");
    EXPECT_EQ(runMrac("batch " + (dir / "a.bvh").string() + " -o " + out.string(), &log), 4) << log;
    EXPECT_NE(log.find(out.string() + ": an mrac run or a batch shard (--shard) is writing to this output folder"),
              std::string::npos)
        << log;
    ASSERT_EQ(::flock(fd, LOCK_UN), 0);
  }
  ::close(fd);
  // Free again: both work.
  ASSERT_EQ(runMrac("batch " + (dir / "a.bvh").string() + " -o " + out.string(), &log), 0) << log;
  ASSERT_EQ(runMrac(run, &log), 0) << log;
  fs::remove_all(dir);
}

// Links: a linked clip's outputs are named from the link's path in the folder, a linked folder is
// searched (a link back up does not loop), and a broken or looping link is one bad clip, not the end
// of the batch.
TEST(Cli, BatchFollowsLinksAndReportsBrokenOnes) {
  const fs::path root = tempDir("links"), in = root / "in", elsewhere = root / "elsewhere", shared = root / "shared";
  fs::create_directories(in);
  fs::create_directories(elsewhere);
  fs::create_directories(shared / "deeper");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / "real.bvh", 120);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", elsewhere / "target.bvh", 120);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", shared / "deeper" / "inner.bvh", 120);
  fs::create_symlink(elsewhere / "target.bvh", in / "linked.bvh");  // a clip outside the folder
  fs::create_directory_symlink(shared, in / "lib");  // a folder outside
  fs::create_directory_symlink(in, shared / "deeper" / "up");  // ... with a link back up: a loop
  fs::create_symlink("self.bvh", in / "self.bvh");  // a link to itself
  fs::create_symlink("nowhere.bvh", in / "broken.bvh");  // a broken link
  std::string log;
  const int rc = runMrac("batch " + in.string() + " -o " + (root / "out").string(), &log);
  EXPECT_NE(rc, 0) << log;
  EXPECT_NE(rc, 3) << "a bad link stopped the batch: " << log;
  EXPECT_NE(rc, 4) << log;
  const fs::path out = root / "out";
  expectCompleteOutputs(out, "real");
  expectCompleteOutputs(out, "linked");
  expectCompleteOutputs(out, "lib_deeper_inner");
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_NE(e.path().filename().string().rfind("..", 0), 0u) << "named from the link's target: " << e.path();
  const json summary = readJson(out / "summary.json");
  std::map<std::string, json> by_name;
  for (const auto& r : summary["clips"]) by_name[r["name"].get<std::string>()] = r;
  EXPECT_EQ(by_name.size(), 5u) << summary.dump(2);
  EXPECT_EQ(by_name["self"]["status"], "failed");
  EXPECT_NE(by_name["self"]["summary"].get<std::string>().find("loop"), std::string::npos) << by_name["self"];
  EXPECT_EQ(by_name["broken"]["status"], "failed");
  EXPECT_NE(by_name["broken"]["summary"].get<std::string>().find("broken"), std::string::npos) << by_name["broken"];
  bool loop_listed = false;
  for (const auto& f : summary["skipped_files"])
    loop_listed |= f["path"].get<std::string>().find("up") != std::string::npos;
  EXPECT_TRUE(loop_listed) << "the link back up is listed as skipped: " << summary["skipped_files"];
  fs::remove_all(root);
}

// Devices and FIFOs given as files are refused at once (they bypassed the size limits: /dev/zero read
// ~1 GB then bad_alloc, a FIFO blocked forever, a manifest line naming /dev/zero hung the batch).
TEST(Cli, DevicesAndFifosAreRefusedAsFiles) {
  const fs::path dir = tempDir("special");
  const std::string fifo = (dir / "params.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string clip = MRAC_DATA_DIR "/demo_reach_wave.bvh", o = " -o " + (dir / "o").string();
  const std::string bin = std::string("timeout 60 ") + MRAC_BINARY + " ";
  std::string log;
  EXPECT_EQ(shell(bin + "run " + clip + " --params /dev/zero" + o, &log), 2) << log;
  EXPECT_NE(log.find("/dev/zero: cannot read the parameter file: a device, not a regular file"), std::string::npos)
      << log;
  EXPECT_EQ(shell(bin + "run " + clip + " --params " + fifo + o, &log), 2) << log;
  EXPECT_NE(log.find("FIFO"), std::string::npos) << log;
  EXPECT_EQ(shell(bin + "run " + clip + " --robot /dev/zero" + o, &log), 3) << log;
  EXPECT_NE(log.find("/dev/zero: cannot read the robot config: a device"), std::string::npos) << log;
  EXPECT_EQ(shell(bin + "run " + clip + " --urdf /dev/zero" + o, &log), 3) << log;
  EXPECT_NE(log.find("/dev/zero: cannot read the URDF file: a device"), std::string::npos) << log;
  std::ofstream(dir / "take.amc") << ":FULLY-SPECIFIED\n1\n";
  EXPECT_EQ(shell(bin + "run " + (dir / "take.amc").string() + " --asf " + fifo + o, &log), 3) << log;
  EXPECT_NE(log.find(fifo + ": a FIFO"), std::string::npos) << log;
  // An output file to report on or verify that is a FIFO (H5Fopen blocked).
  EXPECT_EQ(shell(bin + "report " + fifo, &log), 3) << log;
  EXPECT_NE(log.find(fifo + ": a FIFO"), std::string::npos) << log;
  // A manifest naming a device and a FIFO among good clips: those two fail, the batch goes on.
  trimBvh(clip, dir / "good.bvh", 120);
  const std::string clip_fifo = (dir / "pipe.bvh").string();
  ASSERT_EQ(::mkfifo(clip_fifo.c_str(), 0600), 0);
  std::ofstream(dir / "list.txt") << "good.bvh\n/dev/zero\npipe.bvh\n";
  const int rc = shell(bin + "batch " + (dir / "list.txt").string() + o, &log);
  EXPECT_NE(rc, 124) << "timed out: " << log;
  EXPECT_NE(rc, 0) << log;
  expectCompleteOutputs(dir / "o", "good");
  const json rows = readJson(dir / "o" / "summary.json")["clips"];
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NE(rows[1]["summary"].get<std::string>().find("/dev/zero: a device, not a regular file"), std::string::npos)
      << rows[1];
  EXPECT_NE(rows[2]["summary"].get<std::string>().find("FIFO"), std::string::npos) << rows[2];
  fs::remove_all(dir);
}

// A full disk (a file-size limit: writes fail with EFBIG as with ENOSPC, SIGXFSZ ignored): exit 4 with
// the system's reason, no temporary left (it crashed in HDF5's exit handler with SIGSEGV and left
// NAME.h5.tmp-PID); an output folder that takes no file at all is refused before any computing.
TEST(Cli, FullDiskIsAnOutputErrorWithNoTemporaries) {
  const fs::path dir = tempDir("full");
  fs::create_directories(dir / "in");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / "in" / "a.bvh", 150);
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / "in" / "b.bvh", 150);
  const std::string bin = std::string(MRAC_BINARY) + " ";
  std::string log;
  // 100 kB: the folder check passes, the first .h5 does not fit.
  EXPECT_EQ(
      shell("ulimit -f 100; trap '' XFSZ; " + bin + "batch " + (dir / "in").string() + " -o " + (dir / "o").string(),
            &log),
      4)
      << log;
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  expectNoTemporaries(dir / "o");
  EXPECT_EQ(shell("ulimit -f 100; trap '' XFSZ; " + bin + "run " + (dir / "in" / "a.bvh").string() + " -o " +
                      (dir / "r").string(),
                  &log),
            4)
      << log;
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  expectNoTemporaries(dir / "r");
  // 2 kB: not even the folder check fits, refused before any clip is read.
  EXPECT_EQ(
      shell("ulimit -f 2; trap '' XFSZ; " + bin + "batch " + (dir / "in").string() + " -o " + (dir / "p").string(),
            &log),
      4)
      << log;
  EXPECT_NE(log.find("cannot write in the output folder: File too large"), std::string::npos) << log;
  EXPECT_EQ(log.find("[1/2]"), std::string::npos) << log;
  expectNoTemporaries(dir / "p");
  EXPECT_EQ(shell("ulimit -f 2; trap '' XFSZ; " + bin + "run " + (dir / "in" / "a.bvh").string() + " -o " +
                      (dir / "q").string(),
                  &log),
            4)
      << log;
  EXPECT_NE(log.find("cannot write in the output folder: File too large"), std::string::npos) << log;
  expectNoTemporaries(dir / "q");
  // A really full file system where one can be mounted (root, in a private mount namespace that ends
  // with the shell): a 300 kB tmpfs. The clips are refused before the work (the disk they need is more
  // than is free), the batch going on; with the check off (MRAC_SKIP_DISK_CHECK=1) the writes fail with
  // ENOSPC.
  const fs::path mnt = dir / "mnt";
  fs::create_directories(mnt);
  if (shell("unshare -m true") == 0) {
    auto full = [&](const std::string& env, const std::string& out) {
      return shell("unshare -m sh -c \"mount -t tmpfs -o size=300k tmpfs " + mnt.string() + " && { " + env + bin +
                       "batch " + (dir / "in").string() + " -o " + (mnt / out).string() + "; echo rc=\\$?; ls -a " +
                       (mnt / out).string() + "; }\"",
                   &log);
    };
    EXPECT_EQ(full("", "checked"), 0) << log;
    EXPECT_NE(log.find("rc=7"), std::string::npos) << log;  // clips failed
    EXPECT_NE(log.find("/mnt/checked: 0 MB free, "), std::string::npos) << log;
    EXPECT_NE(log.find("in/b.bvh needs about "), std::string::npos) << log;
    EXPECT_EQ(log.find(".h5"), std::string::npos) << log;
    const int rc = full("MRAC_SKIP_DISK_CHECK=1 ", "o");
    EXPECT_EQ(rc, 0) << log;
    EXPECT_NE(log.find("rc=4"), std::string::npos) << log;
    EXPECT_NE(log.find("No space left on device"), std::string::npos) << log;
    EXPECT_EQ(log.find(".tmp-"), std::string::npos) << log;
    EXPECT_NE(log.find("summary.json"), std::string::npos) << log;
  } else {
    std::printf("no private mount namespace here: the tmpfs part is not run (the file-size limit above is)\n");
  }
  fs::remove_all(dir);
}

namespace {

// Starts `args` (mrac with its arguments), waits until an HDF5 temporary (NAME.h5.tmp-PID) appears in
// `watch`, sends `sig`. Returns false when the process ended before any temporary was seen.
bool signalWhileWriting(const std::vector<std::string>& args, const fs::path& watch, int sig, int* status) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(MRAC_BINARY));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(MRAC_BINARY, argv.data());
    _exit(127);
  }
  bool seen = false;
  while (!seen) {
    std::error_code ec;
    for (fs::directory_iterator it(watch, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
      seen |= it->path().filename().string().find(".h5.tmp-" + std::to_string(pid)) != std::string::npos;
    if (seen) break;
    if (waitpid(pid, status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ::kill(pid, sig);
  waitpid(pid, status, 0);
  return true;
}

}  // namespace

// SIGTERM or SIGINT while an output is being written (run, batch): the temporaries are removed and
// the process still ends by the signal (it left NAME.h5.tmp-PID, up to full size).
TEST(Cli, SignalsWhileWritingLeaveNoTemporaries) {
  const fs::path dir = tempDir("signals");
  fs::create_directories(dir / "in");
  for (int k = 0; k < 3; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / "in" / ("c" + std::to_string(k) + ".bvh"), 600);
  struct Case {
    const char* what;
    std::vector<std::string> args;
    fs::path out;
    int sig;
  };
  const std::vector<Case> cases = {
      {"run, SIGTERM",
       {"run", MRAC_DATA_DIR "/demo_reach_wave.bvh", "-o", (dir / "run").string()},
       dir / "run",
       SIGTERM},
      {"run, SIGINT",
       {"run", MRAC_DATA_DIR "/demo_reach_wave.bvh", "-o", (dir / "run2").string()},
       dir / "run2",
       SIGINT},
      {"batch, SIGINT",
       {"batch", (dir / "in").string(), "-o", (dir / "batch").string(), "--jobs", "2"},
       dir / "batch",
       SIGINT},
      {"batch, SIGTERM", {"batch", (dir / "in").string(), "-o", (dir / "batch2").string()}, dir / "batch2", SIGTERM},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    bool caught = false;
    for (int attempt = 0; attempt < 5 && !caught; ++attempt) {
      fs::remove_all(c.out);
      fs::create_directories(c.out);
      int status = 0;
      caught = signalWhileWriting(c.args, c.out, c.sig, &status);
      if (!caught) continue;
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == c.sig) << "status " << status;
      expectNoTemporaries(c.out);
    }
    EXPECT_TRUE(caught) << "never saw a temporary to interrupt";
  }
  fs::remove_all(dir);
}

// trajectory.json (4 MB for a 6 s clip, half of the disk use; the .h5 holds the same) only on request;
// a run without it removes an earlier run's, which would describe another output.
TEST(Cli, TrajectoryJsonOnlyOnRequest) {
  const fs::path dir = tempDir("trajjson");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", dir / "a.bvh", 120);
  const std::string run = "run " + (dir / "a.bvh").string() + " -o " + (dir / "o").string();
  std::string log;
  ASSERT_EQ(runMrac(run, &log), 0) << log;
  EXPECT_FALSE(fs::exists(dir / "o" / "a.trajectory.json"));
  EXPECT_FALSE(
      readJson(dir / "o" / "a.report.json")["input"]["parameters"].contains("json_trajectory"));  // "no": as before
  ASSERT_EQ(runMrac(run + " --json-trajectory yes", &log), 0) << log;
  const json t = readJson(dir / "o" / "a.trajectory.json");
  EXPECT_EQ(t["q"].size(), readJson(dir / "o" / "a.report.json")["steps"].get<size_t>());
  // Recorded with the other parameters (it was not).
  EXPECT_EQ(readJson(dir / "o" / "a.report.json")["input"]["parameters"]["json_trajectory"], "yes");
  EXPECT_EQ(
      json::parse(
          mrac::formats::readClipOutput((dir / "o" / "a.h5").string()).attributes.at("parameters"))["json_trajectory"],
      "yes");
  ASSERT_EQ(runMrac(run, &log), 0) << log;
  EXPECT_FALSE(fs::exists(dir / "o" / "a.trajectory.json"));
  // A batch redoes an up-to-date clip when it is asked for the JSON now (it skipped it, and wrote none).
  const std::string batch = "batch " + (dir / "a.bvh").string() + " -o " + (dir / "b").string();
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  EXPECT_FALSE(fs::exists(dir / "b" / "a.trajectory.json"));
  ASSERT_EQ(runMrac(batch + " --json-trajectory yes", &log), 0) << log;
  EXPECT_TRUE(fs::exists(dir / "b" / "a.trajectory.json"));
  EXPECT_EQ(readJson(dir / "b" / "summary.json")["parameters"]["json_trajectory"], "yes");
  fs::remove_all(dir);
}

// ---- Issue 18 "Bounded resources" and issue 13 "Configs and messages" ---------------------------

// Every numeric flag of run, batch and verify has a range; a value outside it, or one that is not a
// number, is a usage error (exit 2) naming the flag, why, and the accepted range, before any work.
TEST(Cli, EveryNumericFlagIsBoundedWithAReason) {
  const fs::path out = tempDir("bounds");
  const std::string digits309 = "1" + std::string(308, '0');
  const std::vector<std::pair<std::string, std::string>> rows = {
      {"--sim-timestep 1e-9", "take days"},
      {"--sim-timestep 1e-300", "below 1e-05 s"},
      {"--sim-timestep 0.01", "unstable"},
      {"--rate 1e6", "above 2000 Hz"},
      {"--rate 1", "too coarse"},
      {"--rate " + digits309, "above 2000 Hz"},
      {"--rate 1e999", "beyond the range"},
      {"--rate abc", "expected a number, got 'abc'"},
      {"--rate nan", "NaN"},
      {"--rate inf", "finite"},
      {"--landmark-smoothing 1e6", "above 0.5 s"},
      {"--landmark-smoothing -1", "negative"},
      {"--speed 1e-6", "below 0.01"},
      {"--speed 1000", "above 100"},
      {"--units -1", "must be positive"},
      {"--units 1e9", "above 100 m"},
      {"--margin -0.01", "leave the sole"},
      {"--skip-frames 1.5", "whole number"},
      {"--skip-frames " + digits309, "above 1e+07"},
      {"--skip-frames -3", "negative"},
      {"--amc-rate 0", "below 1 Hz"},
      {"--friction 0", "without friction"},
      {"--friction 100", "above 5"},
      {"--collision-margin -0.1", "interpenetrate"},
      {"--collision-margin 5", "above 0.09 m"},
      {"--pd-bandwidth 0", "below 0.1 Hz"},
      {"--pd-leg-bandwidth 1e9", "above 100 Hz"},
      {"--sim-contact-timeconst 1e-9", "below 0.0001 s"},
      {"--slip-limit 0", "below 0.0001 m"},
      {"--slip-limit 1e3", "above 1 m"},
  };
  for (const auto& [args, says] : rows) {
    SCOPED_TRACE(args);
    const std::string flag = args.substr(0, args.find(' '));
    std::string log;
    EXPECT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh " + args + " -o " + out.string(), &log), 2) << log;
    EXPECT_NE(log.find(flag + ":"), std::string::npos) << log;
    EXPECT_NE(log.find(says), std::string::npos) << log;
    EXPECT_NE(log.find("(accepted: "), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(out / "demo_reach_wave.h5"));
  }
  // verify's simulation flags are the same flags.
  std::string log;
  std::ofstream(out / "some.h5") << "x";
  EXPECT_EQ(runMrac("verify --sim-timestep 1e-9 " + (out / "some.h5").string(), &log), 2) << log;
  EXPECT_NE(log.find("take days"), std::string::npos) << log;
  // verify's and report's own numeric flags: the "309-digit range" of CLI::PositiveNumber is gone.
  for (const std::string& args : {"verify --control-rate abc ", "verify --control-rate 1e9 ", "verify --friction -3 ",
                                  "report --friction 1e6 "}) {
    SCOPED_TRACE(args);
    EXPECT_EQ(runMrac(args + (out / "some.h5").string(), &log), 2) << log;
    EXPECT_NE(log.find("(accepted: "), std::string::npos) << log;
    EXPECT_LT(log.size(), 400u) << log;
  }
  // The --params file goes through the same bounds.
  {
    std::ofstream p(out / "p.json");
    p << R"({"sim_timestep": 1e-9})";
  }
  EXPECT_EQ(
      runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --params " + (out / "p.json").string() + " -o " + out.string(),
              &log),
      2)
      << log;
  EXPECT_NE(log.find("p.json: parameter 'sim_timestep'"), std::string::npos) << log;
  EXPECT_NE(log.find("take days"), std::string::npos) << log;
  // The values at the ends of the ranges are accepted (the run itself is checked elsewhere: --help only).
  EXPECT_EQ(runMrac("run --sim-timestep 1e-5 --rate 2000 --speed 0.01 --units 0 --landmark-smoothing 0.5 --help", &log),
            0)
      << log;
  EXPECT_NE(log.find("[50 to 2000 Hz]"), std::string::npos) << log;  // the range is in the help
  EXPECT_EQ(runMrac("run --skip-frames 1e3 --help", &log), 0) << log;  // a whole number written as 1e3
  fs::remove_all(out);
}

// The derived quantity: a clip's control steps, (duration / speed + lead-in + lead-out) × rate, have
// a ceiling (kMaxControlSteps); the message names the clip, its duration and the flags that make it.
TEST(Cli, ControlStepsOfAClipHaveACeilingNamingTheFlags) {
  const fs::path out = tempDir("steps");
  std::string log;
  // The demo clip (11 s) at a hundredth of its speed and 2000 Hz: 2.2 million steps.
  EXPECT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --speed 0.01 --rate 2000 -o " + out.string(), &log), 2)
      << log;
  for (const char* s :
       {"demo_reach_wave.bvh", "10.99", "--speed 0.01", "--rate 2000", "control steps", "ceiling of 1000000"})
    EXPECT_NE(log.find(s), std::string::npos) << log << "\nmissing: " << s;
  EXPECT_FALSE(fs::exists(out / "demo_reach_wave.h5"));
  // With --verify, the simulation steps: 442,267 control steps (under their ceiling) × 50 per step.
  EXPECT_EQ(
      runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --verify --sim-timestep 1e-5 --speed 0.05 --rate 2000 -o " +
                  out.string(),
              &log),
      2)
      << log;
  for (const char* s :
       {"makes 451867 control steps", "--sim-timestep 1e-05 s", "2.25934e+07 simulation steps", "ceiling of 2e+07"})
    EXPECT_NE(log.find(s), std::string::npos) << log << "\nmissing: " << s;
  // In a batch that clip fails with the same message and the others go on.
  fs::create_directories(out / "in");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "in" / "short.bvh", 12);
  fs::copy_file(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "in" / "long.bvh");
  runMrac("batch " + (out / "in").string() + " --speed 0.02 --rate 2000 -o " + (out / "o").string(), &log);
  EXPECT_NE(log.find("ceiling of 1000000"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(out / "o" / "short.report.json")) << log;
  EXPECT_FALSE(fs::exists(out / "o" / "long.report.json")) << log;
  fs::remove_all(out);
}

// --jobs: at most 256, and capped at the machine's cores (with a warning) unless --jobs-over-cores.
TEST(Cli, BatchJobsAreBoundedAndCappedAtTheCores) {
  const fs::path out = tempDir("jobs");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 24);
  std::string log;
  EXPECT_EQ(runMrac("batch " + (out / "short.bvh").string() + " --jobs 10000 -o " + (out / "o").string(), &log), 2)
      << log;
  EXPECT_NE(log.find("--jobs: 10000 is above 256"), std::string::npos) << log;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string over = std::to_string(cores + 1);
  ASSERT_EQ(runMrac("batch " + (out / "short.bvh").string() + " --jobs " + over + " -o " + (out / "o").string(), &log),
            0)
      << log;
  EXPECT_NE(log.find("--jobs " + over + " is more than the " + std::to_string(cores) + " cores"), std::string::npos)
      << log;
  ASSERT_EQ(runMrac("batch " + (out / "short.bvh").string() + " --jobs " + over + " --jobs-over-cores -o " +
                        (out / "o2").string(),
                    &log),
            0)
      << log;
  EXPECT_EQ(log.find("cores of this machine"), std::string::npos) << log;
  fs::remove_all(out);
}

// An unknown subcommand is named (CLI11 alone said "A subcommand is required").
TEST(Cli, UnknownSubcommandIsNamed) {
  std::string log;
  EXPECT_EQ(runMrac("rnu clip.bvh", &log), 2) << log;
  EXPECT_NE(log.find("unknown command 'rnu'"), std::string::npos) << log;
  EXPECT_NE(log.find("did you mean 'run'"), std::string::npos) << log;
  EXPECT_NE(log.find("run, batch, report, verify, inspect"), std::string::npos) << log;
  EXPECT_EQ(runMrac("", &log), 2) << log;  // none at all: CLI11's message, still a usage error
  EXPECT_EQ(runMrac("--version", &log), 0) << log;
}

// When the self-collision clearance is what limits the IK (it falls below --collision-margin), the
// report's reason names the capsule pair, by link and config index, and the time (issue 13). On ASIMO
// the feet's capsules stand 3.5 cm apart: a 4 cm margin cannot be kept. `mrac report` regenerates the
// same verdict and reasons (the clearance reason was dropped: the pair is recorded in ik now).
TEST(Cli, ClearanceReasonNamesTheCapsulePair) {
  const fs::path out = tempDir("capsules");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 240);
  std::string log;
  const int rc = runMrac("run " + (out / "short.bvh").string() + " --collision-margin 0.04 -o " + out.string(), &log);
  ASSERT_TRUE(rc == 0 || rc == 5) << log;
  const json rep = readJson(out / "short.report.json");
  ASSERT_NE(rep["verdict"], "infeasible") << rep.dump(2);
  std::string reason;
  for (const auto& r : rep["reasons"])
    if (r.get<std::string>().rfind("self-collision clearance fell to", 0) == 0) reason = r.get<std::string>();
  ASSERT_FALSE(reason.empty()) << rep["reasons"].dump(2);
  EXPECT_NE(reason.find(" between the capsules of r_foot and l_foot "), std::string::npos) << reason;
  EXPECT_NE(reason.find("(collision_capsules["), std::string::npos) << reason;
  EXPECT_NE(reason.find(" at t = "), std::string::npos) << reason;
  EXPECT_NE(log.find("between the capsules of"), std::string::npos) << log;  // on the terminal too
  EXPECT_EQ(rep["ik"]["min_self_collision_pair"]["links"], json::array({"r_foot", "l_foot"})) << rep["ik"].dump(2);
  ASSERT_EQ(runMrac("report " + (out / "short.h5").string(), &log), rc) << log;
  const json again = readJson(out / "short.report.json");
  EXPECT_EQ(again["verdict"], rep["verdict"]);
  EXPECT_EQ(again["reasons"], rep["reasons"]);
  EXPECT_EQ(again["ik"], rep["ik"]);
  fs::remove_all(out);
}

// `inspect` on a file it does not read (a .c3d) says which formats it takes (was a JSON parse error).
// Robots by name (issue 14): `mrac robots` lists them, `--robot NAME` and `inspect NAME` take them from
// any folder; an unknown name is refused with the names there are.
TEST(Cli, RobotsByName) {
  const fs::path out = tempDir("robots");
  std::string log;
  const std::string cd = "cd " + out.string() + " && ";
  ASSERT_EQ(runMrac("robots", &log), ::mrac::test::corpusDir().empty() ? 3 : 0) << log;  // 3: a corpus URDF missing
  EXPECT_NE(log.find("asimo        54.00 kg  34 DoF  urdf "), std::string::npos) << log;
  for (const char* n : {"  g1 ", "  g1_23dof ", "  h1 ", "  talos "})
    EXPECT_NE(log.find(n), std::string::npos) << n << log;
  EXPECT_NE(log.find("package:// URDFs are searched in"), std::string::npos) << log;
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  ASSERT_EQ(std::system((cd + MRAC_BINARY " run short.bvh --robot asimo -o o > log.txt 2>&1").c_str()), 0);
  EXPECT_TRUE(fs::is_regular_file(out / "o" / "short.h5"));
  EXPECT_EQ(runMrac("inspect asimoo", &log), 3) << log;
  EXPECT_NE(log.find("no robot named 'asimoo'"), std::string::npos) << log;
  EXPECT_EQ(runMrac("run " + (out / "short.bvh").string() + " --robot asimoo -o " + (out / "p").string(), &log), 3)
      << log;
  EXPECT_NE(log.find("asimo, g1, g1_23dof, h1, talos"), std::string::npos) << log;
  fs::remove_all(out);
}

// A .c3d is a clip (issue 17): a broken one is refused with the byte offset; an .fbx is not a format.
TEST(Cli, InspectOfABrokenC3dOrAnFbx) {
  const fs::path out = tempDir("c3d");
  std::ofstream(out / "take.c3d", std::ios::binary)
      << std::string("\x02\x50\x00\x00\x01\x0b", 6) << std::string(506, '\0');
  std::string log;
  EXPECT_EQ(runMrac("inspect " + (out / "take.c3d").string(), &log), 3) << log;
  EXPECT_NE(log.find("take.c3d: byte 0: the parameter section starts at block 2"), std::string::npos) << log;
  std::ofstream(out / "scene.fbx") << "{}";
  EXPECT_EQ(runMrac("inspect " + (out / "scene.fbx").string(), &log), 3) << log;
  EXPECT_NE(log.find("scene.fbx: '.fbx' is not a format mrac reads"), std::string::npos) << log;
  EXPECT_NE(log.find(".bvh"), std::string::npos) << log;
  EXPECT_NE(log.find(".amc"), std::string::npos) << log;
  EXPECT_NE(log.find(".c3d"), std::string::npos) << log;
  EXPECT_EQ(log.find("JSON"), std::string::npos) << log;
  EXPECT_EQ(log.find("json.exception"), std::string::npos) << log;
  fs::remove_all(out);
}

// A binary file named .bvh: the message says it is binary and prints none of its bytes.
TEST(Cli, BinaryFileNamedBvhIsSaidToBeBinary) {
  const fs::path out = tempDir("binary");
  std::string bytes = std::string(
      "\x7f"
      "ELF\x02\x01\x01\x00\x1b[2J\x07\x08",
      14);
  for (int i = 0; i < 256; ++i) bytes += static_cast<char>(i);
  std::ofstream(out / "take.bvh", std::ios::binary) << bytes;
  for (const std::string& args : {"run " + (out / "take.bvh").string() + " -o " + (out / "o").string(),
                                  "inspect " + (out / "take.bvh").string()}) {
    SCOPED_TRACE(args);
    std::string log;
    EXPECT_EQ(runMrac(args, &log), 3) << log;
    EXPECT_NE(log.find("take.bvh:1: a binary file, not BVH text"), std::string::npos) << log;
    for (const char c : log) {
      const unsigned char u = static_cast<unsigned char>(c);
      EXPECT_TRUE(u == '\n' || (u >= 0x20 && u != 0x7f)) << "a control byte " << static_cast<int>(u) << " in: " << log;
    }
  }
  fs::remove_all(out);
}

namespace {
const char* kTinyAsf =
    ":version 1.10\n:name t\n:units\n  mass 1.0\n  length 1\n  angle deg\n:root\n   order TX TY TZ RX RY RZ\n"
    "   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n  begin\n     id 1\n     name upper\n"
    "     direction 1 0 0\n     length 10\n     axis 0 0 90 XYZ\n     dof rx ry\n  end\n  begin\n     id 2\n"
    "     name %BONE%\n     direction 0 -1 0\n     length 5\n     axis 0 0 0 XYZ\n     dof rx\n  end\n"
    ":hierarchy\n  begin\n    root upper\n    upper %BONE%\n  end\n";
std::string tinyAsf(const std::string& bone) {
  std::string s = kTinyAsf;
  for (size_t at; (at = s.find("%BONE%")) != std::string::npos;) s.replace(at, 6, bone);
  return s;
}
}  // namespace

// A wrong --asf: the AMC's bone names are checked against it, the first unknown bone named, with a
// hint that the skeleton may not be the clip's.
TEST(Cli, WrongAsfIsRefusedNamingTheFirstUnknownBone) {
  const fs::path out = tempDir("wrong_asf");
  std::ofstream(out / "right.asf") << tinyAsf("lower");
  std::ofstream(out / "wrong.asf") << tinyAsf("elbow");
  std::ofstream(out / "take.amc") << ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 0 0 90\nupper 0 90\nlower 10\n";
  std::string log;
  EXPECT_EQ(runMrac("run " + (out / "take.amc").string() + " --asf " + (out / "wrong.asf").string() + " -o " +
                        (out / "o").string(),
                    &log),
            3)
      << log;
  EXPECT_NE(log.find("take.amc:6: unknown bone 'lower'"), std::string::npos) << log;
  EXPECT_NE(log.find("wrong.asf has no bone of that name"), std::string::npos) << log;
  EXPECT_NE(log.find("--asf"), std::string::npos) << log;
  fs::remove_all(out);
}

// The ASF an AMC clip was read with is an input: its resolved path and SHA-256 are in the report's
// input record (and so in the .h5, which holds the report).
TEST(Cli, AsfUsedIsRecordedWithItsHash) {
  MRAC_REQUIRE_CORPUS(corpus);
  const fs::path out = tempDir("asf_record");
  // The first 120 frames of a CMU clip, its ASF found beside it.
  const std::string src = corpus + "/mocap/cmu-asfamc/07_05-walk.amc";
  {
    std::ifstream in(src);
    std::ofstream amc(out / "07_05-walk.amc");
    std::string line;
    int frame = 0;
    while (std::getline(in, line)) {
      if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) && line.find(' ') == std::string::npos &&
          ++frame > 120)
        break;
      amc << line << "\n";
    }
  }
  fs::copy_file(corpus + "/mocap/cmu-asfamc/07-walk.asf", out / "07-walk.asf");
  std::string log;
  const int rc = runMrac("run " + (out / "07_05-walk.amc").string() + " -o " + (out / "o").string(), &log);
  ASSERT_TRUE(rc == 0 || rc == 5) << log;
  const json in = readJson(out / "o" / "07_05-walk.report.json")["input"];
  ASSERT_TRUE(in.contains("asf")) << in.dump(2);
  EXPECT_EQ(fs::path(in["asf"].get<std::string>()), fs::weakly_canonical(out / "07-walk.asf"));
  EXPECT_EQ(in["asf_sha256"].get<std::string>().size(), 64u);
  // A batch redoes the clip when its ASF changed since (and only then).
  fs::create_directories(out / "in");
  fs::copy_file(out / "07_05-walk.amc", out / "in" / "07_05-walk.amc");
  fs::copy_file(out / "07-walk.asf", out / "in" / "07-walk.asf");
  runMrac("batch " + (out / "in").string() + " -o " + (out / "b").string(), &log);
  ASSERT_TRUE(fs::exists(out / "b" / "07_05-walk.report.json")) << log;
  runMrac("batch " + (out / "in").string() + " -o " + (out / "b").string(), &log);
  EXPECT_NE(log.find("07_05-walk: "), std::string::npos) << log;
  EXPECT_NE(log.find("(up to date)"), std::string::npos) << log;
  std::ofstream(out / "in" / "07-walk.asf", std::ios::app) << "# edited\n";
  runMrac("batch " + (out / "in").string() + " -o " + (out / "b").string(), &log);
  EXPECT_NE(log.find("07_05-walk: "), std::string::npos) << log;
  EXPECT_EQ(log.find("(up to date)"), std::string::npos) << log;
  EXPECT_EQ(log.find("FAILED"), std::string::npos) << log;
  // A BVH clip has no ASF.
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 24);
  ASSERT_EQ(runMrac("run " + (out / "short.bvh").string() + " -o " + (out / "o").string(), &log), 0) << log;
  EXPECT_FALSE(readJson(out / "o" / "short.report.json")["input"].contains("asf"));
  fs::remove_all(out);
}

// Progress of `mrac run` (issue 18): on stderr only, when asked (--progress yes) or when stderr is a
// terminal (auto: never in a test, whose stderr is a file); stdout carries none of it.
TEST(Cli, RunProgressGoesToStderrOnlyWhenAsked) {
  const fs::path out = tempDir("progress");
  trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", out / "short.bvh", 120);
  auto run = [&](const std::string& flag, std::string& so, std::string& se) {
    const std::string cmd = std::string(MRAC_BINARY) + " run " + (out / "short.bvh").string() + " " + flag + " -o " +
                            (out / "o").string() + " > " + (out / "stdout").string() + " 2> " +
                            (out / "stderr").string();
    const int rc = std::system(cmd.c_str());
    std::stringstream a, b;
    a << std::ifstream(out / "stdout").rdbuf();
    b << std::ifstream(out / "stderr").rdbuf();
    so = a.str(), se = b.str();
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  std::string so, se;
  ASSERT_EQ(run("--progress yes", so, se), 0) << so << se;
  EXPECT_NE(se.find("mrac run: IK "), std::string::npos) << se;
  EXPECT_NE(se.find("mrac run: filter "), std::string::npos) << se;
  EXPECT_NE(se.find("steps (100%)"), std::string::npos) << se;
  EXPECT_EQ(so.find("steps ("), std::string::npos) << so;
  EXPECT_NE(so.find("feasible"), std::string::npos) << so;  // the verdict is on stdout as before
  for (const char* flag : {"", "--progress auto", "--progress no"}) {
    SCOPED_TRACE(flag);
    ASSERT_EQ(run(flag, so, se), 0) << so << se;
    EXPECT_EQ(se.find("steps ("), std::string::npos) << se;
    EXPECT_EQ(so.find("steps ("), std::string::npos) << so;
  }
  ASSERT_EQ(run("--progress maybe", so, se), 2) << so << se;
  std::string log;  // batch has its own progress (clips), not this flag
  EXPECT_EQ(runMrac("batch " + (out / "short.bvh").string() + " --progress yes -o " + (out / "b").string(), &log), 2)
      << log;
  fs::remove_all(out);
}

// The landmark pre-filter's work (frames × window) has a ceiling too: a long clip replayed fast with a
// wide pre-filter is refused before the IK, naming --landmark-smoothing and --speed.
TEST(Cli, LandmarkSmoothingWorkHasACeiling) {
  const fs::path out = tempDir("smoothing_work");
  {
    std::ofstream b(out / "long.bvh");
    b << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
         "Yrotation\n"
         "  JOINT Chest\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n"
         "      OFFSET 0 10 0\n    }\n  }\n}\nMOTION\nFrames: 60000\nFrame Time: 0.0083333\n";
    for (int i = 0; i < 60000; ++i) b << "0 90 0 0 0 0 0 0 0\n";
  }
  std::string log;
  // 60,000 frames at 120 Hz × speed 100, sigma 0.5 s: a window of 36,001 frames, 2.2e9 > 2e9.
  EXPECT_EQ(
      runMrac("run " + (out / "long.bvh").string() + " --speed 100 --landmark-smoothing 0.5 -o " + out.string(), &log),
      2)
      << log;
  for (const char* s : {"long.bvh: 60000 frames", "--speed 100", "--landmark-smoothing 0.5", "ceiling of 2e+09"})
    EXPECT_NE(log.find(s), std::string::npos) << log << "\nmissing: " << s;
  fs::remove_all(out);
}

// mrac verify bounds the simulation of a recorded output the same way: 221 s of motion at a 0.01 ms
// step (2.2e7 steps) is refused before the replay starts.
TEST(Cli, VerifyRefusesASimulationPastItsCeiling) {
  const fs::path out = tempDir("verify_ceiling");
  std::string log;
  // The demo clip 20 times slower at 50 Hz: 221 s of output in 11,057 steps (about 5 s to compute).
  ASSERT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --speed 0.05 --rate 50 -o " + out.string(), &log) % 5, 0)
      << log;
  const int rc = runMrac("verify --sim-timestep 1e-5 " + (out / "demo_reach_wave.h5").string(), &log);
  if (log.find("built without MuJoCo") != std::string::npos) GTEST_SKIP() << log;
  EXPECT_EQ(rc, 2) << log;  // a refused bound is a usage error, as every bounded flag (was 3, a bad input file)
  EXPECT_NE(log.find("s of motion at --sim-timestep 1e-05 s is 2.2"), std::string::npos) << log;
  EXPECT_NE(log.find("over the ceiling of 2e+07 per replay"), std::string::npos) << log;
  fs::remove_all(out);
}

// Hostile output files through the binary (issue 18; the whole catalogue is in test_bad_inputs): a
// clear error naming the file and the dataset or field, exit 3, never a crash; valid HDF5 written by
// another tool (an integer-typed rate) is read.
TEST(Cli, HostileOutputFilesGetAClearErrorNotACrash) {
  const fs::path out = tempDir("hostile_h5");
  const mrac::Robot robot = mrac::formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string seed = (out / "seed.h5").string();
  mrac::h5test::writeSeed(seed, robot, MRAC_MODELS_DIR "/asimo");
  auto hostile = [&](const std::string& name, const std::function<bool(hid_t)>& mutate) {
    const std::string path = (out / (name + ".h5")).string();
    fs::copy_file(seed, path, fs::copy_options::overwrite_existing);
    const hid_t f = mrac::h5test::openForWriting(path);
    EXPECT_TRUE(mutate(f)) << name;
    H5Fclose(f);
    return path;
  };
  std::string log;
  ASSERT_EQ(runMrac("report " + seed, &log), 0) << log;
  const std::string count17 =
      hostile("count17", [](hid_t f) { return mrac::h5test::setValue(f, "support/polygon_count", 3, 0, 17); });
  for (const char* cmd : {"report ", "inspect "}) {
    EXPECT_EQ(runMrac(cmd + count17, &log), 3) << log;
    EXPECT_NE(log.find(count17 + ": dataset 'support/polygon_count' row 3: 17 is not an integer in [0, 16]"),
              std::string::npos)
        << log;
  }
  const std::string ik = hostile("ik", [](hid_t f) {
    return mrac::h5test::setStringAttr(f, "/", "report", R"({"ik": {"hand_error_median_m": []}})");
  });
  EXPECT_EQ(runMrac("report " + ik, &log), 3) << log;
  EXPECT_NE(log.find(ik + ": attribute 'report': ik.hand_error_median_m is not a pair"), std::string::npos) << log;
  const std::string bytes = hostile(
      "bytes", [](hid_t f) { return mrac::h5test::setStringAttr(f, "/", "parameters", "{\"a\": \"\xff\x1b[2J\"}"); });
  EXPECT_EQ(runMrac("report " + bytes, &log), 3) << log;
  EXPECT_NE(log.find(bytes + ": attribute 'parameters': not valid JSON (at byte"), std::string::npos) << log;
  EXPECT_EQ(log.find('\xff'), std::string::npos) << log;
  // --overlay reads the recorded speed: the same checks, not nlohmann's raw "[json.exception...]" text.
  const std::string overlay = "report --overlay " + (out / "ov").string() + " ";
  EXPECT_EQ(runMrac(overlay + bytes, &log), 3) << log;
  EXPECT_NE(log.find("mrac report: " + bytes + ": attribute 'parameters': not valid JSON (at byte"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("json.exception"), std::string::npos) << log;
  EXPECT_EQ(log.find('\xff'), std::string::npos) << log;
  const std::string array =
      hostile("array", [](hid_t f) { return mrac::h5test::setStringAttr(f, "/", "parameters", "[1, 2]"); });
  EXPECT_EQ(runMrac(overlay + array, &log), 3) << log;
  EXPECT_NE(log.find(array + ": attribute 'parameters': not a JSON object"), std::string::npos) << log;
  EXPECT_EQ(log.find("json.exception"), std::string::npos) << log;
  const std::string speed = hostile(
      "speed", [](hid_t f) { return mrac::h5test::setStringAttr(f, "/", "parameters", R"({"speed": "fast"})"); });
  EXPECT_EQ(runMrac(overlay + speed, &log), 3) << log;
  EXPECT_NE(log.find(speed + ": attribute 'parameters': speed is not a number"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "ov_x.svg"));
  EXPECT_EQ(runMrac(overlay + seed, &log), 0) << log;
  EXPECT_TRUE(fs::exists(out / "ov_x.svg"));
  EXPECT_EQ(runMrac("inspect " + bytes, &log), 0) << log;  // printed with the bytes escaped
  EXPECT_NE(log.find("\\xFF\\x1B[2J"), std::string::npos) << log;
  EXPECT_EQ(log.find('\xff'), std::string::npos) << log;
  const std::string rate =
      hostile("rate", [](hid_t f) { return mrac::h5test::setNumberAttr(f, "/", "rate", 100, H5T_STD_I32LE); });
  ASSERT_EQ(runMrac("inspect " + rate, &log), 0) << log;  // was "mrac inspect: stod"
  EXPECT_NE(log.find("8 at 100 Hz"), std::string::npos) << log;
  fs::remove_all(out);
}

// Issue 15: `mrac batch --shard K/N`, `mrac merge`, `mrac batch --slurm` (docs/cluster.md).
namespace {

// The clip names in each shard summary of OUT (shard k of n → names).
std::map<int, std::set<std::string>> shardNames(const fs::path& out, int n) {
  std::map<int, std::set<std::string>> m;
  for (int k = 1; k <= n; ++k) {
    const json j = readJson(out / ("summary.shard-" + std::to_string(k) + "-of-" + std::to_string(n) + ".json"));
    for (const auto& c : j["clips"]) m[k].insert(c["name"].get<std::string>());
    EXPECT_EQ(j["shard"]["k"], k);
    EXPECT_EQ(j["shard"]["positions"].size(), j["clips"].size());
  }
  return m;
}

}  // namespace

TEST(Cli, BatchShardsPartitionTheLibraryStably) {
  // 60 clips (unreadable ones: they fail at once, each in its shard's summary) in nested folders.
  const fs::path in = tempDir("shard_in"), out = tempDir("shard_out"), out2 = tempDir("shard_out2"),
                 whole = tempDir("shard_whole");
  std::set<std::string> all;
  for (int k = 0; k < 60; ++k) {
    const fs::path dir = in / ("set" + std::to_string(k % 3)) / (k % 2 ? "a" : "b");
    fs::create_directories(dir);
    std::ofstream(dir / ("take" + std::to_string(k) + ".bvh")) << "HIERARCHY\nnot a skeleton\n";
    all.insert("set" + std::to_string(k % 3) + "_" + (k % 2 ? "a" : "b") + "_take" + std::to_string(k));
  }
  constexpr int kShards = 4;
  std::string log;
  for (int k = 1; k <= kShards; ++k)
    ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --shard " + std::to_string(k) + "/4", &log), 7)
        << log;  // 7: its clips failed, as a whole batch of them would
  const auto shards = shardNames(out, kShards);
  std::map<std::string, int> shard_of;
  for (const auto& [k, names] : shards) {
    EXPECT_GT(names.size(), 5u) << "shard " << k << " of 60 clips in 4";  // a hash, not a degenerate cut
    for (const auto& n : names) EXPECT_TRUE(shard_of.emplace(n, k).second) << n << " in two shards";
  }
  EXPECT_EQ(shard_of.size(), all.size());
  for (const auto& n : all) EXPECT_TRUE(shard_of.count(n)) << n << " in no shard";

  // The merge is the whole batch's summary (timings aside), failures included: exit 7 as the batch.
  ASSERT_EQ(runMrac("merge " + out.string(), &log), 7) << log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + whole.string(), &log), 7) << log;
  EXPECT_EQ(mrac::test::csvWithoutSeconds(out / "summary.csv"), mrac::test::csvWithoutSeconds(whole / "summary.csv"));
  EXPECT_EQ(mrac::test::jsonWithoutSeconds(out / "summary.json"),
            mrac::test::jsonWithoutSeconds(whole / "summary.json"));
  EXPECT_EQ(mrac::test::csvWithoutSeconds(out / "summary.csv").size(), 61u);
  EXPECT_EQ(mrac::test::textReplacing(out / "index.html", out.string(), "OUT"),
            mrac::test::textReplacing(whole / "index.html", whole.string(), "OUT"));

  // Clips added elsewhere in the library (a new folder, one beside the others) move no other clip.
  fs::create_directories(in / "new");
  std::ofstream(in / "new" / "extra.bvh") << "HIERARCHY\n";
  std::ofstream(in / "set0" / "a" / "aaa_first.bvh") << "HIERARCHY\n";
  for (int k = 1; k <= kShards; ++k)
    ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out2.string() + " --shard " + std::to_string(k) + "/4", &log),
              7)
        << log;
  size_t seen = 0;
  for (const auto& [k, names] : shardNames(out2, kShards))
    for (const auto& n : names) {
      ++seen;
      if (shard_of.count(n)) EXPECT_EQ(shard_of[n], k) << n << " moved from shard " << shard_of[n] << " to " << k;
    }
  EXPECT_EQ(seen, all.size() + 2);

  // Malformed shards are a usage error naming what is expected.
  for (const char* bad : {"0/4", "5/4", "4", "a/b", "1/0", "-1/4"}) {
    EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --shard=" + bad, &log), 2) << bad << log;
    EXPECT_NE(log.find("expected K/N with 1 <= K <= N"), std::string::npos) << log;
  }
  for (const auto& d : {in, out, out2, whole}) fs::remove_all(d);
}

TEST(Cli, ShardsWriteSideBySideAndMergeIntoTheOneMachineSummary) {
  const fs::path in = tempDir("shards2_in"), out = tempDir("shards2_out"), whole = tempDir("shards2_whole");
  for (int k = 0; k < 6; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 200 + 20 * k);
  std::ofstream(in / "broken.bvh") << "HIERARCHY\n";
  std::string log;
  // Three shards at once into one folder: none refused, none disturbed.
  const std::string shard = std::string(MRAC_BINARY) + " batch " + in.string() + " -o " + out.string() + " --shard ";
  const std::string both = "(" + shard + "1/3 > /dev/null 2>&1; echo $? > " + (out / "rc1").string() + ") & (" + shard +
                           "2/3 > /dev/null 2>&1; echo $? > " + (out / "rc2").string() + ") & (" + shard +
                           "3/3 > /dev/null 2>&1; echo $? > " + (out / "rc3").string() + ") & wait";
  ASSERT_EQ(std::system(("bash -c '" + both + "'").c_str()), 0);
  int failed_shard = 0;
  for (int k = 1; k <= 3; ++k) {
    const std::string rc = fileText(out / ("rc" + std::to_string(k)));
    EXPECT_TRUE(rc == "0\n" || rc == "7\n") << "shard " << k << ": exit " << rc;  // 7: the one with broken.bvh
    failed_shard += rc == "7\n";
    fs::remove(out / ("rc" + std::to_string(k)));
  }
  EXPECT_EQ(failed_shard, 1);
  for (int k = 0; k < 6; ++k) expectCompleteOutputs(out, "clip" + std::to_string(k));
  expectNoTemporaries(out);
  EXPECT_FALSE(fs::exists(out / "summary.csv")) << "a shard writes only its own summary";

  // A shard missing: named, with how to rerun it, and nothing merged (exit 8).
  const fs::path second = out / "summary.shard-2-of-3.json";
  const std::string kept = fileText(second);
  fs::remove(second);
  EXPECT_EQ(runMrac("merge " + out.string(), &log), 8) << log;
  EXPECT_NE(log.find("shard 2/3: missing"), std::string::npos) << log;
  EXPECT_NE(log.find("rerun shards 2"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "summary.csv"));
  // Another batch's summary (other parameters) in its place: named too.
  json other = json::parse(kept);
  other["parameters_sha256"] = "0123456789abcdef";
  std::ofstream(second) << other.dump();
  EXPECT_EQ(runMrac("merge " + out.string(), &log), 8) << log;
  EXPECT_NE(log.find("shard 2/3: other parameters"), std::string::npos) << log;
  // The shard rerun (its clips up to date): the merge goes through.
  const int rc2 = runMrac("batch " + in.string() + " -o " + out.string() + " --shard 2/3", &log);
  EXPECT_TRUE(rc2 == 0 || rc2 == 7) << log;
  EXPECT_NE(log.find("shard 2/3"), std::string::npos) << log;
  EXPECT_EQ(runMrac("merge " + out.string(), &log), 7) << log;  // broken.bvh failed, as in one batch
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + whole.string(), &log), 7) << log;
  EXPECT_EQ(mrac::test::csvWithoutSeconds(out / "summary.csv"), mrac::test::csvWithoutSeconds(whole / "summary.csv"));
  EXPECT_EQ(mrac::test::jsonWithoutSeconds(out / "summary.json"),
            mrac::test::jsonWithoutSeconds(whole / "summary.json"));
  EXPECT_EQ(mrac::test::textReplacing(out / "index.html", out.string(), "OUT"),
            mrac::test::textReplacing(whole / "index.html", whole.string(), "OUT"));

  // The same shard twice is refused (its own lock), and a whole batch beside shards.
  {
    const int fd = ::open((out / ".mrac-batch.shard-1-of-3.lock").c_str(), O_RDWR);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --shard 1/3", &log), 4) << log;
    EXPECT_NE(log.find("shard 1/3 of this batch is already running"), std::string::npos) << log;
    const int rc_other =
        runMrac("batch " + in.string() + " -o " + out.string() + " --shard 3/3", &log);  // another shard
    EXPECT_TRUE(rc_other == 0 || rc_other == 7) << log;
    ::close(fd);
    const int shared = ::open((out / ".mrac-batch.lock").c_str(), O_RDWR);
    ASSERT_EQ(::flock(shared, LOCK_SH | LOCK_NB), 0);  // as a running shard holds it
    EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string(), &log), 4) << log;
    EXPECT_NE(log.find("a batch shard (--shard) is writing"), std::string::npos) << log;
    ::close(shared);
  }
  for (const auto& d : {in, out, whole}) fs::remove_all(d);
}

TEST(Cli, BatchSlurmWritesAnArrayOfShardsAndADependentMerge) {
  const fs::path in = tempDir("slurmjobs_in"), out = tempDir("slurmjobs_out"), whole = tempDir("slurmjobs_whole");
  for (int k = 0; k < 5; ++k)
    trimBvh(MRAC_DATA_DIR "/demo_reach_wave.bvh", in / ("clip" + std::to_string(k) + ".bvh"), 200);
  std::string log;
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + out.string() +
                        " --rate 100 --no-collision --slurm --array-size 3 --sbatch-option time=0:05:00 "
                        "--sbatch-option=--mem=500M",
                    &log),
            0)
      << log;
  const std::string batch = fileText(out / "slurm" / "mrac-batch.sbatch"),
                    merge = fileText(out / "slurm" / "mrac-merge.sbatch"),
                    submit = fileText(out / "slurm" / "submit.sh");
  EXPECT_NE(batch.find("#SBATCH --array=1-3\n"), std::string::npos) << batch;
  EXPECT_NE(batch.find("#SBATCH --requeue\n"), std::string::npos) << batch;
  EXPECT_NE(batch.find("#SBATCH --time=0:05:00\n#SBATCH --mem=500M\n"), std::string::npos) << batch;
  EXPECT_NE(batch.find("--shard \"${SLURM_ARRAY_TASK_ID}/3\""), std::string::npos) << batch;
  EXPECT_EQ(batch.find("'--slurm"), std::string::npos) << batch;  // not among the arguments
  EXPECT_NE(merge.find(" merge '" + out.string() + "'"), std::string::npos) << merge;
  EXPECT_NE(submit.find("--dependency=afterany:"), std::string::npos) << submit;
  EXPECT_FALSE(fs::exists(out / "clip0.h5")) << "--slurm processes no clip";
  // Each task as Slurm would run it, then the merge: the one-machine batch's summary.
  for (int k = 1; k <= 3; ++k) {
    const std::string cmd = "SLURM_ARRAY_TASK_ID=" + std::to_string(k) + " bash " +
                            (out / "slurm" / "mrac-batch.sbatch").string() + " > /dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << "task " << k;
  }
  EXPECT_EQ(std::system(("bash " + (out / "slurm" / "mrac-merge.sbatch").string() + " > /dev/null 2>&1").c_str()), 0);
  ASSERT_EQ(runMrac("batch " + in.string() + " -o " + whole.string() + " --rate 100 --no-collision", &log), 0) << log;
  EXPECT_EQ(mrac::test::csvWithoutSeconds(out / "summary.csv"), mrac::test::csvWithoutSeconds(whole / "summary.csv"));
  EXPECT_EQ(mrac::test::jsonWithoutSeconds(out / "summary.json"),
            mrac::test::jsonWithoutSeconds(whole / "summary.json"));
  EXPECT_EQ(readJson(out / "summary.json")["parameters"]["rate"], 100);
  // --shard with --slurm is a usage error; --jobs 2 asks each task for 2 CPUs.
  EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --slurm --shard 1/2", &log), 2) << log;
  EXPECT_EQ(runMrac("batch " + in.string() + " -o " + out.string() + " --slurm --jobs 2", &log), 0) << log;
  EXPECT_NE(fileText(out / "slurm" / "mrac-batch.sbatch").find("#SBATCH --cpus-per-task=2\n"), std::string::npos);
  for (const auto& d : {in, out, whole}) fs::remove_all(d);
}
