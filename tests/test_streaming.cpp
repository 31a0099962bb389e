// The streamed record (issue 18, docs/architecture.md "Streaming a long clip"): `mrac run` appends the
// filter's record to the .h5's temporary a chunk at a time and keeps in memory only what the report
// page and robot.csv read. Its outputs are those of the whole record in memory: every HDF5 dataset
// and attribute (read back with the HDF5 library, compared bit for bit), the report, the page and
// robot.csv byte for byte; on the demo clip and on a corpus clip whose filter loses balance (reruns
// with the preview and the stops before the loss: several temporaries alive at once).
#include <hdf5.h>

#include <sys/resource.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/page_record.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_csv.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/row_spill_file.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/solve_ik.hpp"
#include "mrac/mocap/retarget.hpp"
#include "run_settings.hpp"
#include "test_util.hpp"

using namespace mrac;
namespace fs = std::filesystem;

namespace {

// Every object's attributes and every dataset's values, as bytes: name → bytes (strings as text).
using Contents = std::map<std::string, std::string>;

std::string attrBytes(hid_t a) {
  const hid_t t = H5Aget_type(a), s = H5Aget_space(a);
  std::string out;
  if (H5Tget_class(t) == H5T_STRING) {
    char* p = nullptr;  // the writer's variable-length UTF-8 strings, read as they are stored
    EXPECT_TRUE(H5Tis_variable_str(t) > 0);
    if (H5Aread(a, t, &p) >= 0 && p) out = p;
    if (p) H5free_memory(p);
  } else {
    double x = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &x);
    out.assign(reinterpret_cast<const char*>(&x), sizeof x);
  }
  H5Sclose(s);
  H5Tclose(t);
  return out;
}

herr_t eachAttr(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto& [c, prefix] = *static_cast<std::pair<Contents*, std::string>*>(data);
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  std::string bytes = attrBytes(a);
  if (prefix == "." && std::strcmp(name, "report") == 0) {  // the report JSON without its timings (run to run)
    nlohmann::json j = nlohmann::json::parse(bytes);
    j.erase("timing_s");
    bytes = j.dump();
  }
  (*c)[prefix + "@" + name] = bytes;
  H5Aclose(a);
  return 0;
}

herr_t eachObject(hid_t file, const char* name, const H5O_info_t* info, void* data) {
  Contents& c = *static_cast<Contents*>(data);
  const hid_t o = H5Oopen(file, name, H5P_DEFAULT);
  std::pair<Contents*, std::string> at{&c, name};
  hsize_t idx = 0;
  H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, &idx, eachAttr, &at);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t t = H5Dget_type(o), s = H5Dget_space(o);
    const hssize_t n = H5Sget_simple_extent_npoints(s);
    hsize_t dims[4] = {0, 0, 0, 0};
    const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
    std::string v = "shape";
    for (int k = 0; k < rank; ++k) v += " " + std::to_string(dims[k]);
    v += ":";
    if (H5Tget_class(t) == H5T_STRING) {
      std::vector<char*> p(static_cast<size_t>(n));
      EXPECT_TRUE(H5Tis_variable_str(t) > 0);
      if (n > 0 && H5Dread(o, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) >= 0)
        for (char* x : p) v += std::string(x ? x : "") + "\n";
      if (n > 0) H5Dvlen_reclaim(t, s, H5P_DEFAULT, p.data());
    } else {
      std::vector<double> x(static_cast<size_t>(n));
      if (n > 0) H5Dread(o, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data());
      v.append(reinterpret_cast<const char*>(x.data()), x.size() * sizeof(double));
    }
    c[name] = v;
    H5Sclose(s);
    H5Tclose(t);
  } else {
    c[std::string(name) + "/"] = "group";
  }
  H5Oclose(o);
  return 0;
}

Contents contents(const std::string& path) {
  Contents c;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << path;
  if (f < 0) return c;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, eachObject, &c, H5O_INFO_BASIC);
  H5Fclose(f);
  return c;
}

// The temporaries (NAME.EXT.tmp-PID[.N]) in `dir`.
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> t;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) t.push_back(e.path().filename().string());
  return t;
}

// The report JSON with its timings left out (they differ run to run).
std::string reportWithoutTimings(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(test::fileText(path));
  j.erase("timing_s");
  return j.dump();
}

// One clip through the pipeline and mrac run's outputs, with the record in memory or streamed.
void runOutputs(const Robot& robot, const SkeletonMotion& motion, const tool::RunSettings& s, const fs::path& dir,
                bool streamed) {
  fs::create_directories(dir);
  const tool::ClipPaths paths = tool::clipPaths(dir.string(), "clip");
  PipelineOptions po = tool::pipelineOptions(s);
  if (streamed) tool::streamRecord(po, paths.h5, robot, s);
  const ClipOutput out = processMotion(robot, motion, po);
  EXPECT_EQ(out.result.sink != nullptr, streamed);
  EXPECT_EQ(out.trajectory.spill != nullptr, streamed);  // the IK's trajectory in its file, not in memory
  if (streamed) EXPECT_EQ(out.trajectory.q.rows() + out.trajectory.v.rows() + out.trajectory.a.rows(), 0);
  if (streamed) {  // in memory: the time only (the page and robot.csv read the .h5 back)
    EXPECT_GT(out.result.steps(), 0);
    ClipResult r = out.result;
    r.forEachTable([&](const Table& t) { EXPECT_TRUE(&t == &r.time || t.rows() == 0) << t.rows() << " rows kept"; });
    // One temporary: the kept run's; those of the runs discarded (the first run of a clip the preview
    // balances, the stops tried before the loss) went with their records.
    const std::vector<std::string> t = temporaries(dir);
    EXPECT_EQ(t.size(), 1u) << (t.empty() ? "" : t[0]);
  }
  tool::ClipInputs in;
  in.clip_path = motion.source;
  tool::writeClipOutputs(paths, robot, out, in, s, nullptr);
}

// The outputs in memory and streamed compared; the report of the clip returned.
nlohmann::json expectSameOutputs(const Robot& robot, const SkeletonMotion& motion, const tool::RunSettings& s,
                                 const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mrac_test_stream_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  runOutputs(robot, motion, s, dir / "memory", false);
  runOutputs(robot, motion, s, dir / "streamed", true);
  for (const char* sub : {"memory", "streamed"})  // no temporary left, the same files
    for (const auto& e : fs::directory_iterator(dir / sub))
      EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
  const Contents a = contents((dir / "memory" / "clip.h5").string()),
                 b = contents((dir / "streamed" / "clip.h5").string());
  EXPECT_GT(a.size(), 60u);
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end()) {
      ADD_FAILURE() << name << ": " << k << " missing in the streamed file";
      continue;
    }
    EXPECT_TRUE(it->second == v) << name << ": " << k << " differs";
  }
  for (const auto& [k, v] : b) EXPECT_TRUE(a.count(k)) << name << ": " << k << " only in the streamed file";
  EXPECT_EQ(reportWithoutTimings((dir / "memory" / "clip.report.json").string()),
            reportWithoutTimings((dir / "streamed" / "clip.report.json").string()));
  std::vector<std::string> texts = {"clip.html", "clip.robot.csv"};
  if (s.json_trajectory == "yes") {  // streamed: read back from the .h5 (a and tau not kept)
    EXPECT_TRUE(fs::exists(dir / "streamed" / "clip.trajectory.json"));
    texts.push_back("clip.trajectory.json");
  }
  for (const std::string& f : texts)
    EXPECT_TRUE(test::fileText(dir / "memory" / f) == test::fileText(dir / "streamed" / f)) << name << ": " << f;
  nlohmann::json report = nlohmann::json::parse(test::fileText(dir / "memory" / "clip.report.json"));
  fs::remove_all(dir);
  return report;
}

}  // namespace

TEST(Streaming, DemoClipOutputsAreTheWholeRecords) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  const SkeletonMotion motion = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh", tool::clipReadOptions(s));
  s.json_trajectory = "yes";
  expectSameOutputs(robot, motion, s, "demo");
  s.json_trajectory = "no";
  s.link_poses = true;  // links/ streamed too; robot.csv with the torques and the base (tau kept)
  s.csv_effort = s.csv_base = true;
  expectSameOutputs(robot, motion, s, "demo_links");
}

// The landmarks made as the IK asks for them (retarget on demand) are the clip's frames bit for bit,
// in any order asked, low-passed, cut to a prefix and low-passed, and through the IK.
TEST(Streaming, LandmarksMadeOnDemandAreTheClipsFrames) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  const SkeletonMotion motion = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh", tool::clipReadOptions(s));
  const LandmarkMotion whole = retarget(motion, robot), lazy = retarget(motion, robot, {}, true);
  ASSERT_TRUE(lazy.frames.empty());
  ASSERT_NE(lazy.frame_source, nullptr);
  ASSERT_EQ(lazy.frameCount(), static_cast<int>(whole.frames.size()));
  const int n = lazy.frameCount();
  auto same = [](const LandmarkFrame& a, const LandmarkFrame& b) {
    return std::memcmp(a.p.data(), b.p.data(), sizeof a.p) == 0 &&
           std::memcmp(a.R.data(), b.R.data(), sizeof a.R) == 0 && a.valid == b.valid;
  };
  auto expectSame = [&](const LandmarkMotion& a, const LandmarkMotion& b, const std::string& what) {
    ASSERT_EQ(a.frameCount(), b.frameCount()) << what;
    const int m = a.frameCount();
    std::vector<int> order;  // backwards, jumping about, then forwards
    for (int i = m - 1; i >= 0; i -= 7) order.push_back(i);
    for (int i = 0; i < 50; ++i) order.push_back((i * 7919) % m);
    for (int i = 0; i < m; ++i) order.push_back(i);
    int differ = 0;
    for (int i : order) differ += !same(a.frame(i), b.frame(i));
    EXPECT_EQ(differ, 0) << what;
  };
  expectSame(whole, lazy, "raw");
  EXPECT_EQ(lazy.actor_contacts.phases[0].size(), whole.actor_contacts.phases[0].size());
  EXPECT_TRUE(lazy.actor_foot_yaw[1] == whole.actor_foot_yaw[1]);
  LandmarkMotion a = whole, b = lazy;
  ik::smoothLandmarksInPlace(a, 0.03);
  ik::smoothLandmarksInPlace(b, 0.03);
  expectSame(a, b, "low-passed");
  expectSame(lazy, whole, "the source itself is not low-passed");
  a = whole, b = lazy;
  a.keepFirst(n / 3), b.keepFirst(n / 3);
  ik::smoothLandmarksInPlace(a, 0.05);
  ik::smoothLandmarksInPlace(b, 0.05);
  expectSame(a, b, "a prefix low-passed");
  EXPECT_THROW(ik::smoothLandmarksInPlace(b, 0.05), std::logic_error);
  // Through the IK: the same trajectory, to the bit.
  const ik::IkOptions o = tool::pipelineOptions(s).ik;
  a = whole, b = lazy;
  const ik::JointTrajectory ta = ik::solveIkInPlace(robot, a, o), tb = ik::solveIkInPlace(robot, b, o);
  ASSERT_EQ(ta.q.rows(), tb.q.rows());
  EXPECT_TRUE(ta.q.data == tb.q.data && ta.a.data == tb.a.data);
}

// The clip's frames spilled as they are read (ClipReadOptions::frame_spill): BVH and AMC a block at a
// time while reading, C3D once read. The same frames to the bit, in any order read back, and so the
// same landmarks; no file left behind.
TEST(Streaming, ClipFramesSpilledAreTheClipsFrames) {
  const fs::path dir = fs::temp_directory_path() / ("mrac_test_frames_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> clips = {MRAC_DATA_DIR "/demo_reach_wave.bvh"};
  if (const std::string corpus = test::corpusDir(); !corpus.empty()) {  // the AMC and the C3D readers too
    clips.push_back(corpus + "/mocap/cmu-asfamc/131_04-dance.amc");
    clips.push_back(corpus + "/mocap/cmu-c3d/cmu_dribble_shoot_basketball.c3d");
  }
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  for (const std::string& clip : clips) {
    formats::ClipReadOptions o;
    const SkeletonMotion held = formats::readClip(clip, o);
    o.frame_spill = formats::fileRowSpills(dir.string(), "the clip's frames");
    const SkeletonMotion spilled = formats::readClip(clip, o);
    EXPECT_TRUE(fs::is_empty(dir)) << clip;
    ASSERT_EQ(spilled.num_frames, held.num_frames) << clip;
    // Spilled: the whole blocks read (BVH, AMC), or every frame (C3D); at most a block in memory.
    EXPECT_GE(spilled.spilled_frames, held.num_frames - held.num_frames % SkeletonMotion::kMotionBlock) << clip;
    EXPECT_GT(spilled.spilled_frames, 0) << clip;
    EXPECT_LE(spilled.rotations.size(), SkeletonMotion::kMotionBlock * held.joints.size()) << clip;
    validateSkeletonMotion(spilled);
    int differ = 0;
    for (int f : {held.num_frames - 1, 0, held.num_frames / 2, 1})  // back and forth across the blocks
      for (int j = 0; j < held.jointCount(); ++j)
        differ += held.rotation(f, j).coeffs() != spilled.rotation(f, j).coeffs() ||
                  held.localTranslation(f, j) != spilled.localTranslation(f, j);
    for (int f = 0; f < held.num_frames; ++f)
      for (int j = 0; j < held.jointCount(); ++j)
        differ += held.rotation(f, j).coeffs() != spilled.rotation(f, j).coeffs() ||
                  held.localTranslation(f, j) != spilled.localTranslation(f, j);
    EXPECT_EQ(differ, 0) << clip;
    const LandmarkMotion a = retarget(held, robot), b = retarget(spilled, robot);
    ASSERT_EQ(a.frames.size(), b.frames.size());
    for (size_t f = 0; f < a.frames.size(); ++f)
      ASSERT_EQ(std::memcmp(a.frames[f].p.data(), b.frames[f].p.data(), sizeof a.frames[f].p), 0) << clip << " " << f;
  }
  // A full disk while the frames are spilled (a file-size limit, as in the test above): an OutputError
  // naming the folder, what the file holds and the system's reason; nothing left.
  struct rlimit old {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* previous = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  try {
    formats::ClipReadOptions o;
    o.frame_spill = formats::fileRowSpills(dir.string(), "the clip's frames");
    (void)formats::readClip(clips[0], o);
  } catch (const formats::OutputError& e) {
    msg = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, previous);
  EXPECT_EQ(msg.rfind(dir.string() + ": cannot write the clip's frames", 0), 0u) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

// The disk a run takes, estimated before the work (tool::clipDiskNeed), against what the demo clip's
// run writes (the outputs, and while it runs the IK's trajectory and the clip's frames spilled); a
// folder with less free space than that is refused before the work with what is free and needed.
TEST(Streaming, DiskNeedIsEstimatedAndCheckedBeforeTheWork) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  const SkeletonMotion motion = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh", tool::clipReadOptions(s));
  const fs::path dir = fs::temp_directory_path() / ("mrac_test_disk_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  runOutputs(robot, motion, s, dir, true);
  double written = 0;
  for (const auto& e : fs::directory_iterator(dir)) written += static_cast<double>(fs::file_size(e.path()));
  const double steps = static_cast<double>(tool::controlSteps(motion, s));
  written += steps * 8 * (robot.model.nq + 2 * robot.model.nv);  // the spills, gone once the run ends
  written += 8.0 * (4 * motion.jointCount() + 3 * motion.num_tracks) * motion.num_frames;
  const double need = tool::clipDiskNeed(motion, robot, s);
  EXPECT_GT(need, written);
  EXPECT_LT(need, 1.25 * written + 2e6) << written;
  EXPECT_NO_THROW(tool::checkFreeSpace(dir.string(), 1.0, "this run"));
  try {
    tool::checkFreeSpace(dir.string(), 1e18, "this run");
    ADD_FAILURE() << "no error";
  } catch (const formats::OutputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(dir.string() + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(" free, this run needs about 1000000000.0 GB"), std::string::npos) << m;
  }
  fs::remove_all(dir);
}

// A clip longer than kPageAllSteps: the page draws a selection of the rows (page_record.hpp), the same
// selected from the record in memory and read from the streamed .h5. The demo clip played forwards and
// backwards, 44 s.
TEST(Streaming, LongClipPageIsTheSameFromTheOutput) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  const SkeletonMotion once = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh", tool::clipReadOptions(s));
  SkeletonMotion motion = once;
  const int n = once.num_frames, period = 2 * (n - 1), frames = 2 * period + 1;
  motion.rotations.clear(), motion.translations.clear();
  for (int i = 0; i < frames; ++i) {
    const int k = i % period, f = k < n ? k : period - k;
    for (int j = 0; j < once.jointCount(); ++j) motion.rotations.push_back(once.rotation(f, j));
    for (int t = 0; t < once.num_tracks; ++t) motion.translations.push_back(once.translations[f * once.num_tracks + t]);
  }
  motion.num_frames = frames;
  s.json_trajectory = "no";
  const nlohmann::json report = expectSameOutputs(robot, motion, s, "long");
  EXPECT_GT(report["steps"].get<int>(), formats::kPageAllSteps);
}

// CMU 13_26 at 1.5x with the paper's modification: the filter alone loses balance at 2.265 s, the
// preview is planned and the filter run again (balanced); with --preview off the output is stopped
// before the loss (the lost run's record alive while each stop is tried: several temporaries at once).
TEST(Streaming, LostClipOutputsAreTheWholeRecords) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  s.speed = 1.5;
  s.modification = "paper";
  s.yaw_limit = "off";  // the scenario above is the paper's filter's (with the yaw limit the clip is lost)
  s.json_trajectory = "yes";
  const SkeletonMotion motion = formats::readClip(corpus + "/mocap/cmu-bvh/13_26.bvh", tool::clipReadOptions(s));
  const nlohmann::json previewed = expectSameOutputs(robot, motion, s, "13_26");
  EXPECT_TRUE(previewed["preview"]["used"].get<bool>());
  EXPECT_FALSE(previewed["lost"]["lost"].get<bool>());
  s.preview = "off";
  const nlohmann::json stopped = expectSameOutputs(robot, motion, s, "13_26_stopped");
  EXPECT_TRUE(stopped["trajectory"]["stopped"].get<bool>());
}

// A streamed record that is never written (an error before the outputs, or a full disk while the
// filter appends) leaves no temporary: the temporary goes with the record, and a failed append is an
// OutputError naming the file.
TEST(Streaming, TemporaryIsRemovedWhenTheRecordIsDiscardedOrAWriteFails) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  tool::RunSettings s;
  const SkeletonMotion motion = formats::readClip(MRAC_DATA_DIR "/demo_reach_wave.bvh", tool::clipReadOptions(s));
  const fs::path dir = fs::temp_directory_path() / ("mrac_test_stream_discard_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const tool::ClipPaths paths = tool::clipPaths(dir.string(), "clip");
  size_t spill_bytes = 0;  // the IK's trajectory, spilled beside the output
  {
    PipelineOptions po = tool::pipelineOptions(s);
    tool::streamRecord(po, paths.h5, robot, s);
    const ClipOutput out = processMotion(robot, motion, po);
    EXPECT_GT(out.result.steps(), 2 * kRecordChunk);  // appended in several chunks
    EXPECT_EQ(temporaries(dir).size(), 1u);
    spill_bytes = sizeof(double) * out.trajectory.size() * (robot.model.nq + 2 * robot.model.nv);
  }
  EXPECT_TRUE(fs::is_empty(dir));
  // Full: a file-size limit makes the appends fail as on a full disk (SIGXFSZ ignored: EFBIG).
  auto failure = [&](size_t limit) {
    struct rlimit old {};
    EXPECT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
    auto* previous = ::signal(SIGXFSZ, SIG_IGN);
    struct rlimit small = old;
    small.rlim_cur = limit;
    EXPECT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    std::string msg;
    try {
      PipelineOptions po = tool::pipelineOptions(s);
      tool::streamRecord(po, paths.h5, robot, s);
      const ClipOutput out = processMotion(robot, motion, po);
      tool::ClipInputs in;
      in.clip_path = motion.source;
      tool::writeClipOutputs(paths, robot, out, in, s, nullptr);
    } catch (const formats::OutputError& e) {
      msg = e.what();
    }
    ::setrlimit(RLIMIT_FSIZE, &old);
    ::signal(SIGXFSZ, previous);
    EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;  // the system's reason
    EXPECT_TRUE(fs::is_empty(dir)) << (temporaries(dir).empty() ? "" : temporaries(dir)[0]);
    return msg;
  };
  // The IK's trajectory (the first file written) cannot be spilled: the folder and what was written.
  const std::string spill = failure(64 * 1024);
  EXPECT_EQ(spill.rfind(dir.string() + ": cannot write the IK's trajectory", 0), 0u) << spill;
  // It can, the record's temporary cannot grow: the output named.
  const std::string record = failure(spill_bytes + 64 * 1024);
  EXPECT_EQ(record.rfind(paths.h5, 0), 0u) << record;
  fs::remove_all(dir);
}

// The spill (formats::fileRowSpills): what is appended reads back to the bit, from any offset; it
// leaves no file in its folder, even while open; a folder it cannot write in is an OutputError naming
// it. ik::TrajectoryRows reads a spilled trajectory's samples as the tables' (blocks of 1,024).
TEST(Streaming, SpillReadsBackWhatWasAppendedAndLeavesNoFile) {
  const fs::path dir = fs::temp_directory_path() / ("mrac_test_spill_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto spills = formats::fileRowSpills(dir.string());
  const std::shared_ptr<RowSpill> spill = spills();
  EXPECT_TRUE(fs::is_empty(dir));
  std::vector<double> x(5000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.1 * i) * 1e3 + (i % 7 == 0 ? -0.0 : 1e-300 * i);
  spill->append(x.data(), 3000);
  spill->append(x.data() + 3000, 2000);
  std::vector<double> y(1500);
  spill->read(2500, y.data(), y.size());
  EXPECT_EQ(std::memcmp(y.data(), x.data() + 2500, y.size() * sizeof(double)), 0);
  EXPECT_THROW(spill->read(4000, y.data(), 1001), std::logic_error);

  // A trajectory of 2,500 samples (3 blocks) as tables and spilled: the same rows.
  ik::JointTrajectory t;
  t.q = Table(3);
  t.v = Table(2);
  t.a = Table(2);
  ik::JointTrajectory ts = t;
  ts.spill = spills();
  for (int k = 0; k < 2500; ++k) {
    const VecX q = VecX::Constant(3, k + 0.25), v = VecX::Constant(2, -k - 0.5), a = VecX::Constant(2, k * 1e-3);
    t.q.push_back(q);
    t.v.push_back(v);
    t.a.push_back(a);
    std::vector<double> row(q.data(), q.data() + 3);
    row.insert(row.end(), v.data(), v.data() + 2);
    row.insert(row.end(), a.data(), a.data() + 2);
    ts.spill->append(row.data(), row.size());
  }
  ts.spilled_samples = 2500;
  EXPECT_EQ(ts.size(), 2500);
  ik::TrajectoryRows rows(ts);
  for (int k : {0, 1, 1023, 1024, 2499, 5, 2048, 1500}) {  // in order and back
    const ik::TrajectoryRows::Row r = rows.at(k);
    EXPECT_EQ(r.q, t.q[k]);
    EXPECT_EQ(r.v, t.v[k]);
    EXPECT_EQ(r.a, t.a[k]);
  }
  EXPECT_TRUE(fs::is_empty(dir));

  std::string msg;
  try {
    formats::fileRowSpills((dir / "missing").string())();
  } catch (const formats::OutputError& e) {
    msg = e.what();
  }
  EXPECT_EQ(msg.rfind((dir / "missing").string() + ": cannot make a temporary file", 0), 0u) << msg;
  EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;
  fs::remove_all(dir);
}

// robot.csv from a finished output (a streamed record keeps no v): the .h5's tables are checked as
// they are read, a block at a time; a table shorter than `time` is refused naming the file and the
// dataset (the same CSV as from the record in memory: the Streaming.*Outputs tests above).
TEST(Streaming, RobotCsvFromAnOutputRefusesATruncatedTable) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const Model& m = robot.model;
  const fs::path path = fs::temp_directory_path() / ("mrac_test_csv_blocks_" + std::to_string(::getpid()) + ".h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto put = [&](const char* name, hsize_t rows, hsize_t cols) {
    std::vector<double> x(rows * cols);
    for (size_t i = 0; i < x.size(); ++i) x[i] = 0.001 * static_cast<double>(i + 1);
    const hsize_t dims[2] = {rows, cols};
    const hid_t s = H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr);
    const hid_t d = H5Dcreate2(f, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data());
    H5Dclose(d);
    H5Sclose(s);
  };
  put("time", 3000, 1);
  put("q", 3000, m.nq);
  put("v", 2000, m.nv);  // truncated
  H5Fclose(f);
  std::ostringstream csv;
  std::string msg;
  try {
    formats::writeRobotCsvFromOutput(csv, m, path.string(), 200.0, FeasibilityReport(), {});
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  EXPECT_EQ(msg.rfind(path.string() + ": dataset 'v' has 2000 rows, expected 3000", 0), 0u) << msg;
  fs::remove(path);
}
