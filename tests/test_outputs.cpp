// Outputs of one clip: HDF5 datasets and shapes (read back with the HDF5 library), the feasibility
// verdict against the numbers, JSON, atomic writes, SHA-256.
#include <hdf5.h>
#include <cstring>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/page_record.hpp"
#include "mrac/formats/report_reader.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/robot_snapshots.hpp"
#include "mrac/formats/robot_viewer.hpp"
#include "mrac/formats/sha256.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/pipeline/clip_report.hpp"
#include "mrac/pipeline/feasibility.hpp"
#include "test_util.hpp"

using namespace mrac;
namespace fs = std::filesystem;

namespace {
const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}
ClipResult runClip(double speed, double duration) {
  const Robot& r = asimo();
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("l_shoulder_pitch"), 0.7, 2 * M_PI * 0.8 * speed, 0.0},
                                         {r.model.jointIndex("waist_yaw"), 0.4, 2 * M_PI * 0.5 * speed, 0.3}};
  FilterOptions o;
  MracFilter f(r, o);
  const auto s0 = test::referenceAt(r, d, waves, Vec3(0.03, 0.02, 0), 2 * M_PI * 0.7 * speed, 0.0);
  f.reset(s0.q, s0.v);
  ClipRecorder rec(r, 1.0 / o.dt, static_cast<int>(duration / o.dt) + 1);
  for (double t = 0; t < duration; t += o.dt) {
    const auto s = test::referenceAt(r, d, waves, Vec3(0.03, 0.02, 0), 2 * M_PI * 0.7 * speed, t);
    rec.record(t, f.step(s.q, s.v, s.a), s.q, s.v, s.a);
  }
  return rec.result();
}
std::vector<hsize_t> shapeOf(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  if (d < 0) return {};
  const hid_t s = H5Dget_space(d);
  hsize_t dims[4];
  const int n = H5Sget_simple_extent_dims(s, dims, nullptr);
  H5Sclose(s);
  H5Dclose(d);
  return std::vector<hsize_t>(dims, dims + n);
}
fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mrac_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(formats::sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(formats::sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(formats::sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Table rows as vectors (the IK's q, v, a): views into one block; a row of its own appended stays right
// when the block moves.
TEST(Outputs, TableRowsAreViewsAndTakeTheirOwnRows) {
  Table t;
  t.push_back(Vec3(1, 2, 3));
  ASSERT_EQ(t.cols, 3);
  for (int k = 0; k < 100; ++k) t.push_back(t.back() * 2.0 - t[0]);  // reallocates on the way
  ASSERT_EQ(t.rows(), 101);
  EXPECT_TRUE(t[100] == Vec3(1, 2, 3));
  t.data.shrink_to_fit();  // the next row moves the block: the row it copies moves with it
  for (int k = 0; k < 50; ++k) t.push_back(t.back());
  EXPECT_EQ(t.rows(), 151);
  EXPECT_TRUE(t[150] == Vec3(1, 2, 3));
  t[3](1) = -7;
  EXPECT_EQ(t(3, 1), -7);
  t.resizeRows(2);
  EXPECT_EQ(t.size(), 2);
  t.release();
  EXPECT_EQ(t.rows(), 0);
  EXPECT_EQ(t.cols, 3);
}

// The polygons' storage (issue 18): rows in runs of bit-equal rows (NaN padding equal to itself, −0 not
// equal to +0), read back row by row and densely as the rows appended, truncated at any row.
TEST(Outputs, RunTableReadsAsTheDenseRowsItWasGiven) {
  Table dense(3);
  const double rows[][3] = {{1, 2, NAN},   {1, 2, NAN}, {1, 2, NAN}, {1, -0.0, NAN}, {1, 0.0, NAN},
                            {1, 0.0, NAN}, {5, 6, 7},   {1, 2, NAN}, {1, 2, NAN}};
  for (const auto& r : rows) dense.append(Vec3(r[0], r[1], r[2]));
  RunTable t(3);
  for (int i = 0; i < dense.rows(); ++i) t.append(dense[i]);
  EXPECT_EQ(t.rows(), 9);
  EXPECT_EQ(t.runs(), 5);  // {0, 1, 2}, {3}, {4, 5}, {6}, {7, 8}
  EXPECT_EQ(RunTable(dense).runs(), 5);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  const Table back = t.dense();
  ASSERT_EQ(back.rows(), 9);
  for (int i = 0; i < 9; ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(same(t(i, c), dense(i, c))) << i << "," << c;
      EXPECT_TRUE(same(back(i, c), dense(i, c))) << i << "," << c;
      EXPECT_TRUE(same(t[i](c), dense(i, c))) << i << "," << c;
    }
  double part[4 * 3];
  t.copyRows(2, 4, part);  // across three runs
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(same(part[i * 3 + c], dense(2 + i, c))) << i << "," << c;
  t.truncate(5);  // inside the run {4, 5}
  EXPECT_EQ(t.rows(), 5);
  EXPECT_EQ(t.runs(), 3);
  t.append(Vec3(1, 0.0, NAN));  // continues that run
  EXPECT_EQ(t.runs(), 3);
  t.truncate(0);
  EXPECT_EQ(t.rows(), 0);
  EXPECT_EQ(t.runs(), 0);
}

// Rows [first, first + n) of a record, as the next chunk a streaming pipeline would hand on.
ClipResult rowsOf(const ClipResult& r, int first, int n) {
  ClipResult chunk;
  chunk.rate = r.rate;
  chunk.lead_in = r.lead_in;
  chunk.joint_names = r.joint_names;
  std::vector<Table*> to;
  chunk.forEachTable([&](Table& t) { to.push_back(&t); });
  size_t i = 0;
  r.forEachTable([&](const Table& t) {
    Table& c = *to[i++];
    c.cols = t.cols;
    if (t.rows() == r.steps())  // tables not recorded (0 rows) stay empty
      c.data.assign(t.data.begin() + static_cast<long>(first) * t.cols,
                    t.data.begin() + static_cast<long>(first + n) * t.cols);
  });
  for (auto [from, to_poly] : {std::pair{&r.support, &chunk.support}, {&r.support_shrunk, &chunk.support_shrunk}})
    for (int row = first; row < first + n; ++row) to_poly->append((*from)[row]);
  return chunk;
}

// The report's statistics as running accumulators (issue 18, the first stage of streaming a clip):
// the clip's rows added in chunks of any size give the report of the whole record, to the last bit.
TEST(Outputs, FeasibilityFromChunksIsTheWholeRecordsReport) {
  const ClipResult r = runClip(1.8, 6.0);
  const FeasibilityReport whole = assessFeasibility(asimo(), r, FilterOptions().support_margin);
  ASSERT_GT(whole.modified_time, 0.0) << "a clip the filter modifies, for the sums to mean something";
  ASSERT_GT(whole.longest_synchronisation, 0.0);
  const std::string expected = formats::reportJson(whole, "synthetic", "asimo");
  for (int chunk : {1, 7, 1024, r.steps()}) {
    FeasibilityAccumulator acc(asimo(), r.rate, FilterOptions().support_margin);
    for (int k = 0; k < r.steps(); k += chunk) acc.add(rowsOf(r, k, std::min(chunk, r.steps() - k)));
    const FeasibilityReport rep = acc.finish();
    EXPECT_EQ(rep.steps, r.steps()) << chunk;
    EXPECT_EQ(rep.end_speed, whole.end_speed) << chunk;
    EXPECT_EQ(formats::reportJson(rep, "synthetic", "asimo"), expected) << "chunks of " << chunk << " rows";
  }
  // Nothing added: the empty record's report.
  FeasibilityAccumulator none(asimo(), r.rate, FilterOptions().support_margin);
  EXPECT_EQ(
      formats::reportJson(none.finish(), "x", "asimo"),
      formats::reportJson(assessFeasibility(asimo(), rowsOf(r, 0, 0), FilterOptions().support_margin), "x", "asimo"));
}

// The whole report (ClipReport): the feasibility part as its own writer gives it, the input, timings
// and simulations' sections beside it, and a recorded report read back (mrac report, mrac verify)
// written again to the byte.
TEST(Outputs, ClipReportIsWrittenWholeAndReadBack) {
  const ClipResult r = runClip(1.0, 6.0);
  ClipReport c;
  c.feasibility = assessFeasibility(asimo(), r, FilterOptions().support_margin);
  c.clip = "take.amc";
  c.robot = "asimo";
  const std::string feasibility = formats::reportJson(c.feasibility, c.clip, c.robot);
  EXPECT_EQ(formats::reportJson(c), feasibility) << "no section recorded: none written";
  c.input = ClipInput{"take.amc", "ab12", R"({"rate":200.0,"robot":"asimo"})", "cd34", "/mocap/take.asf", "ef56"};
  c.timing = ClipTimings{0.5, 1.25, 2.0, 3.5};
  c.verify_json = R"({"scope":"simulated 1.000 s","filtered":{"verdict":"stands","wall_s":1.5}})";
  c.closed_loop_json = R"({"verdict":"falls","steps":12})";
  const std::string text = formats::reportJson(c);
  ASSERT_EQ(text.back(), '\n');
  nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["input"]["parameters"]["rate"], 200.0);
  EXPECT_EQ(j["input"]["asf"], "/mocap/take.asf");
  EXPECT_EQ(j["input"]["asf_sha256"], "ef56");
  EXPECT_EQ(j["timing_s"]["verify"], 3.5);
  EXPECT_EQ(j["verify"]["scope"], "simulated 1.000 s");
  EXPECT_EQ(j["closed_loop"]["steps"], 12);
  for (const char* k : {"input", "timing_s", "verify", "closed_loop"}) j.erase(k);
  EXPECT_EQ(j, nlohmann::json::parse(feasibility));

  ClipReport back;
  back.feasibility = c.feasibility;
  back.clip = c.clip;
  back.robot = c.robot;
  formats::mergeRecordedReport("take.h5", text, back);
  ASSERT_TRUE(back.input && back.timing);
  EXPECT_EQ(back.input->asf_sha256, "ef56");
  EXPECT_EQ(back.timing->verify, 3.5);
  EXPECT_EQ(formats::reportJson(back), text);
  // Not an AMC clip, not verified: no asf, no verify timing.
  c.input->asf.clear();
  c.input->asf_sha256.clear();
  c.timing->verify.reset();
  j = nlohmann::json::parse(formats::reportJson(c));
  EXPECT_FALSE(j["input"].contains("asf") || j["input"].contains("asf_sha256") || j["timing_s"].contains("verify"));
}

// What a batch row and `mrac inspect` read of a report: the writer's figures back, and older or
// hand-edited reports read leniently (a missing or mistyped field empty or NaN), only a text that is not
// a JSON object refused.
TEST(Outputs, ReportDigestReadsTheWritersFiguresAndOlderReports) {
  const ClipResult r = runClip(1.0, 6.0);
  ClipReport c;
  c.feasibility = assessFeasibility(asimo(), r, FilterOptions().support_margin);
  c.feasibility.clip_start = 1.0;
  c.feasibility.clip_duration = 2.5;
  c.feasibility.usable_until = 2.0;
  c.feasibility.tasks = "upper-body";
  c.clip = "take.bvh";
  c.robot = "asimo";
  c.verify_json = R"({"filtered":{"verdict":"tips"}})";
  const formats::ReportDigest d = formats::reportDigest("take.report.json", formats::reportJson(c));
  EXPECT_EQ(d.verdict, verdictName(c.feasibility.verdict));
  EXPECT_EQ(d.reasons, c.feasibility.reasons);
  EXPECT_EQ(d.simulated, "tips");
  EXPECT_EQ(d.tasks, "upper-body");
  EXPECT_EQ(d.robot, "asimo");
  EXPECT_EQ(d.steps, c.feasibility.steps);
  EXPECT_DOUBLE_EQ(d.duration, 2.5);
  EXPECT_DOUBLE_EQ(d.usable, 1.0);  // usable_until from the clip's first frame
  EXPECT_DOUBLE_EQ(d.reference_time_outside, c.feasibility.reference_time_outside);
  EXPECT_DOUBLE_EQ(d.max_torso_shift, c.feasibility.max_torso_shift);
  EXPECT_DOUBLE_EQ(d.peak_torque, c.feasibility.peak.torque);
  // Before the trajectory section: the output's duration; mistyped fields empty or NaN.
  const formats::ReportDigest old = formats::reportDigest(
      "old.json", R"({"verdict": 3, "reasons": ["a", 7, "b"], "steps": -4, "duration_s": 4.5, "filtered": []})");
  EXPECT_EQ(old.verdict, "");
  EXPECT_EQ(old.reasons, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(old.steps, 0);
  EXPECT_DOUBLE_EQ(old.duration, 4.5);
  EXPECT_DOUBLE_EQ(old.usable, 4.5);
  EXPECT_TRUE(std::isnan(old.max_torso_shift) && std::isnan(old.peak_torque));
  for (const char* bad : {"[1, 2]", "{\"verdict\": ", "\xff\xfe"}) {
    try {
      formats::reportDigest("bad.json", bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(formats::readReportDigest("/nonexistent/x.report.json"), std::runtime_error);
}

TEST(Outputs, Hdf5HasEveryDatasetWithTheRightShape) {
  const ClipResult r = runClip(1.0, 6.0);  // more than one chunk (1024 rows)
  const Model& m = asimo().model;
  const FeasibilityReport rep = assessFeasibility(asimo(), r, FilterOptions().support_margin);
  formats::OutputMetadata meta;
  meta.robot_name = "asimo";
  meta.report_json = formats::reportJson(rep, "synthetic", "asimo");
  const fs::path dir = tempDir("h5");
  const std::string path = (dir / "clip.h5").string();
  formats::writeHdf5(path, asimo(), r, meta);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "clip.h5") << "no temporary left";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hsize_t T = static_cast<hsize_t>(r.steps());
  EXPECT_GE(T, 1200u);
  using S = std::vector<hsize_t>;
  EXPECT_EQ(shapeOf(f, "time"), S({T}));
  EXPECT_EQ(shapeOf(f, "q"), S({T, static_cast<hsize_t>(m.nq)}));
  for (const char* n : {"v", "a", "tau"}) EXPECT_EQ(shapeOf(f, n), S({T, static_cast<hsize_t>(m.nv)})) << n;
  EXPECT_EQ(shapeOf(f, "joint_names"), S({static_cast<hsize_t>(m.nj)}));
  EXPECT_EQ(shapeOf(f, "com"), S({T, 3}));
  for (const char* n : {"zmp/reference", "zmp/commanded", "zmp/output", "feet/right/force", "feet/left/force",
                        "feet/right/zmp", "feet/left/zmp", "feet/right/ankle_moment", "feet/left/ankle_moment"})
    EXPECT_EQ(shapeOf(f, n), S({T, 3})) << n;
  EXPECT_EQ(shapeOf(f, "zmp/net_wrench"), S({T, 6}));
  EXPECT_EQ(shapeOf(f, "torso/desired"), S({T, 7}));
  EXPECT_EQ(shapeOf(f, "torso/modified"), S({T, 7}));
  EXPECT_EQ(shapeOf(f, "torso/delta"), S({T, 6}));
  EXPECT_EQ(shapeOf(f, "support/polygon"), S({T, 2 * kMaxSupportVertices}));
  for (const char* n :
       {"status/mode", "status/flight", "status/distribution", "status/f_t_norm", "feet/right/moment_z"})
    EXPECT_EQ(shapeOf(f, n), S({T})) << n;
  EXPECT_EQ(shapeOf(f, "robot_trajectory/q"), S({T, static_cast<hsize_t>(m.nj)}));
  EXPECT_EQ(shapeOf(f, "robot_trajectory/v"), S({T, static_cast<hsize_t>(m.nj)}));
  for (const char* a :
       {"mrac_version", "robot", "urdf_sha256", "rate", "quaternion_convention", "parameters", "report"})
    EXPECT_GT(H5Aexists(f, a), 0) << a;
  // The datasets are chunked; those that compress by 10× and more (padded polygons, status codes)
  // are compressed, the dense doubles not (deflating them cost more than the pipeline).
  for (const auto& [name, filters] :
       {std::pair<const char*, int>{"q", 0}, {"tau", 0}, {"support/polygon", 2}, {"status/mode", 2}}) {
    const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    const hid_t pl = H5Dget_create_plist(d);
    EXPECT_EQ(H5Pget_layout(pl), H5D_CHUNKED) << name;
    EXPECT_EQ(H5Pget_nfilters(pl), filters) << name;
    H5Pclose(pl);
    H5Dclose(d);
  }
  // robot_trajectory/q, written a block of rows at a time: the joints of q in URDF order.
  {
    const size_t nj = m.source_joint_order.size();
    std::vector<double> qj(T * nj);
    const hid_t dj = H5Dopen2(f, "robot_trajectory/q", H5P_DEFAULT);
    ASSERT_GE(H5Dread(dj, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, qj.data()), 0);
    H5Dclose(dj);
    for (size_t i = 0; i < T; i += 97)
      for (size_t c = 0; c < nj; ++c)
        ASSERT_EQ(qj[i * nj + c], r.q(static_cast<int>(i), 7 + m.source_joint_order[c])) << i << " " << c;
    EXPECT_EQ(qj.back(), r.q(static_cast<int>(T) - 1, 7 + m.source_joint_order.back()));
  }
  // Values survive: read q back.
  std::vector<double> q(T * m.nq);
  const hid_t dq = H5Dopen2(f, "q", H5P_DEFAULT);
  ASSERT_GE(H5Dread(dq, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, q.data()), 0);
  H5Dclose(dq);
  EXPECT_EQ(q, r.q.data);
  H5Fclose(f);
  // And through the reader: every table comes back identical.
  const formats::ClipFile back = formats::readClipOutput(path);
  EXPECT_EQ(back.result.q.data, r.q.data);
  EXPECT_EQ(back.result.tau.data, r.tau.data);
  EXPECT_EQ(back.result.foot_zmp[1].data, r.foot_zmp[1].data);
  EXPECT_EQ(back.result.support.cols, r.support.cols);
  EXPECT_EQ(back.attributes.at("robot"), "asimo");
  fs::remove_all(dir);
}

// The writer and the reader keep HDF5 quiet during their own calls only (formats/mrac/formats/hdf5_quiet.hpp):
// a host program's error handler is the same after them, and it is not called for our failures.
namespace {
herr_t countingHandler(hid_t, void* calls) {
  ++*static_cast<int*>(calls);
  return 0;
}
}  // namespace
TEST(Outputs, Hdf5LeavesTheCallersErrorHandlerAlone) {
  H5E_auto2_t original = nullptr;
  void* original_data = nullptr;
  ASSERT_GE(H5Eget_auto2(H5E_DEFAULT, &original, &original_data), 0);
  int calls = 0;
  ASSERT_GE(H5Eset_auto2(H5E_DEFAULT, countingHandler, &calls), 0);
  auto expectOurs = [&](const char* after) {
    H5E_auto2_t f = nullptr;
    void* d = nullptr;
    ASSERT_GE(H5Eget_auto2(H5E_DEFAULT, &f, &d), 0);
    EXPECT_EQ(f, &countingHandler) << after;
    EXPECT_EQ(d, &calls) << after;
  };
  const fs::path dir = tempDir("h5_handler");
  const std::string bad = (dir / "bad.h5").string();
  std::ofstream(bad) << "not an HDF5 file\n";
  EXPECT_THROW(formats::readClipOutput(bad), std::exception);
  expectOurs("the reader's failure");
  EXPECT_EQ(calls, 0) << "the reader's own failures are reported by its exception, not printed by HDF5";
  const std::string good = (dir / "clip.h5").string();
  formats::writeHdf5(good, asimo(), runClip(1.0, 0.1), formats::OutputMetadata());
  expectOurs("the writer");
  (void)formats::readClipOutput(good);
  expectOurs("the reader's success");
  EXPECT_EQ(calls, 0);
  // The handler is live: a failing call of the program's own still reaches it.
  EXPECT_LT(H5Fopen(bad.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), 0);
  EXPECT_GT(calls, 0);
  H5Eset_auto2(H5E_DEFAULT, original, original_data);
  fs::remove_all(dir);
}

TEST(Outputs, VerdictsFollowTheNumbers) {
  const FeasibilityReport slow = assessFeasibility(asimo(), runClip(0.1, 2.0), 0.015);
  EXPECT_EQ(slow.verdict, Verdict::FeasibleAsIs) << slow.reasons.front();
  EXPECT_EQ(slow.reference_time_outside, 0.0);
  const FeasibilityReport fast = assessFeasibility(asimo(), runClip(1.0, 3.0), 0.015);
  EXPECT_EQ(fast.verdict, Verdict::FeasibleAfterFiltering) << fast.reasons.front();
  EXPECT_GT(fast.reference_time_outside, 0.0);
  EXPECT_GT(fast.reference_max_excursion, 0.0);
  EXPECT_GT(fast.output_min_margin, 0.01);  // the shrunk support keeps the ZMP the margin inside
  EXPECT_GT(fast.max_torso_shift, 0.0);
  EXPECT_GT(fast.peak.torque, 0.0);
  EXPECT_TRUE(fast.finite);
  // The JSON carries the same numbers.
  const auto j = nlohmann::json::parse(formats::reportJson(fast, "c", "asimo"));
  EXPECT_EQ(j["verdict"], "feasible_after_filtering");
  EXPECT_DOUBLE_EQ(j["reference"]["time_outside_s"].get<double>(), fast.reference_time_outside);
  EXPECT_EQ(j["limit_use"]["joints"].size(), static_cast<size_t>(asimo().model.nj));
  // A clip whose torques exceed the limits is infeasible, with the joint named.
  Robot weak = asimo();
  for (auto& e : weak.model.effort_limit) e = 1.0;
  const FeasibilityReport w = assessFeasibility(weak, runClip(0.1, 0.5), 0.015);
  EXPECT_EQ(w.verdict, Verdict::Infeasible);
  EXPECT_NE(w.reasons.front().find("torque limit"), std::string::npos);
}

// A foot standing but carrying (nearly) nothing: the ZMP on the support's edge beyond its sole (the PD
// replay tips it; the torso preview's auto mode plans for it, docs/filter.md). Counted from the split.
TEST(Outputs, AFootUnloadedIsCountedFromTheSplit) {
  ClipResult r = runClip(1.0, 3.0);
  const FeasibilityReport a = assessFeasibility(asimo(), r, 0.015);
  auto unloaded = [&](int i) {
    const double f0 = r.foot_force[0](i, 2), f1 = r.foot_force[1](i, 2);
    return r.flight(i, 0) < 0.5 && f0 + f1 > 0 && std::min(f0, f1) < 0.01 * (f0 + f1);
  };
  int n = 0;
  for (int i = 0; i < r.steps(); ++i) n += unloaded(i);
  EXPECT_DOUBLE_EQ(a.foot_unloaded_time, n / r.rate);
  int moved = 0;  // the left foot's load moved onto the right one at 10 steps where it carried some
  for (int i = 100; moved < 10; ++i) {
    if (unloaded(i)) continue;
    r.foot_force[0][i](2) += r.foot_force[1](i, 2);
    r.foot_force[1][i](2) = 0.0;
    ++moved;
  }
  const FeasibilityReport b = assessFeasibility(asimo(), r, 0.015);
  EXPECT_NEAR(b.foot_unloaded_time, a.foot_unloaded_time + 10 / r.rate, 1e-12);
  const auto j = nlohmann::json::parse(formats::reportJson(b, "c", "asimo"));
  EXPECT_DOUBLE_EQ(j["filtered"]["foot_unloaded_s"].get<double>(), b.foot_unloaded_time);
}

// A clip brought to rest before its loss whose output up to the stop used the torso preview (TALOS on
// CMU 131_04 in upper-body mode): the preview's sentence says it is about that output, in the order the
// pipeline writes it (preview, then the stop) and the order `mrac report` rebuilds it (the stop alone).
TEST(Outputs, PreviewOfAStoppedOutputSaysSo) {
  FeasibilityReport lost;
  lost.lost = true;
  lost.lost_at = 2.97;
  lost.lost_reason = "a leg joint reached its position limit";
  // The output up to the stop infeasible for torque limits (its reasons kept by the loss's) or feasible.
  for (const Verdict v : {Verdict::Infeasible, Verdict::FeasibleAfterFiltering}) {
    SCOPED_TRACE(verdictName(v));
    auto previewed = [v] {
      FeasibilityReport r;
      r.verdict = v;
      r.reasons = {v == Verdict::Infeasible ? "2 joints exceed their torque limit" : "the reference ZMP leaves"};
      r.preview_used = true;
      r.preview_max_offset = 0.0105;
      r.preview_com_height = 0.90;
      r.preview_unloaded_without = 0.04;
      r.foot_unloaded_time = 0.035;
      return r;
    };
    FeasibilityReport pipeline = previewed();
    markPreviewed(pipeline);
    ASSERT_EQ(pipeline.reasons.back().rfind("balanced with the torso preview", 0), 0u);
    EXPECT_NE(pipeline.reasons.back().find("left a foot unloaded for 0.040 s"), std::string::npos)
        << pipeline.reasons.back();
    markStopped(pipeline, lost, 2.467);
    FeasibilityReport rebuilt = previewed();
    markStopped(rebuilt, lost, 2.467);
    EXPECT_EQ(pipeline.reasons, rebuilt.reasons);
    EXPECT_EQ(pipeline.reasons.back().rfind("the output up to the stop is balanced with the torso preview", 0), 0u)
        << pipeline.reasons.back();
    int said = 0;
    for (const std::string& s : pipeline.reasons) said += s.find("torso preview") != std::string::npos;
    EXPECT_EQ(said, 1);
  }
}

TEST(Outputs, AtomicWriteIntoReadOnlyFolderFailsCleanly) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores folder permissions";
  const fs::path dir = tempDir("ro");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  try {
    formats::writeFileAtomic((dir / "x.json").string(), "{}");
    FAIL() << "no error";
  } catch (const formats::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.json"), std::string::npos);
  }
  fs::permissions(dir, fs::perms::owner_all);
  fs::remove_all(dir);
}

TEST(Outputs, AtomicWriteIntoMissingFolderNamesThePath) {
  try {
    formats::writeFileAtomic("/nonexistent_mrac_dir/out.json", "{}");
    FAIL() << "no error";
  } catch (const formats::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_mrac_dir/out.json"), std::string::npos);
  }
}

namespace {
// The report's plots over time (each marks the lead-in, the clip's end or the stop, the loss).
const char* const kTimePlots[] = {
    "zmp_x",      "zmp_y",      "torso_x",    "torso_y", "torso_delta_shift", "torso_delta_rotation",
    "foot_zmp_x", "foot_zmp_y", "foot_forces"};
size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
std::string figure(const std::vector<std::pair<std::string, std::string>>& figs, const std::string& id) {
  for (const auto& [i, svg] : figs)
    if (i == id) return svg;
  ADD_FAILURE() << "no figure " << id;
  return "";
}
}  // namespace

TEST(Outputs, HtmlReportHasEveryPlot) {
  ClipResult r = runClip(1.0, 3.0);
  r.lead_in = 0.5, r.clip_end = 2.5;  // as processMotion records them
  const FeasibilityReport rep = assessFeasibility(asimo(), r, 0.015);
  ASSERT_EQ(rep.verdict, Verdict::FeasibleAfterFiltering);
  // The actor beside the robot in the viewer: the robot's own task frames (a landmark track of the
  // frames' positions every 8th step from the clip's start).
  LandmarkTrack actor;
  actor.start = r.lead_in;
  actor.rate = r.rate / 8;
  {
    Data d(asimo().model);
    for (int i = static_cast<int>(r.lead_in * r.rate); i < r.steps(); i += 8) {
      forwardKinematics(asimo().model, d, r.q[i]);
      std::array<Vec3, kLandmarkCount> p{};
      for (int l = 0; l < kLandmarkCount; ++l) {
        const int f = asimo().taskFrame(landmarkName(static_cast<Landmark>(l)));
        actor.valid[l] = f >= 0;
        if (f >= 0) p[l] = framePlacement(asimo().model, d, f).p;
      }
      actor.p.push_back(p);
    }
  }
  const std::string html = formats::htmlReport(asimo(), r, rep, "synthetic reach", nullptr, nullptr, {}, &actor);
  for (const char* s :
       {"ZMP and support from above", "ZMP x (fore/aft) over time", "ZMP y (lateral) over time",
        "torso fore/aft position", "torso lateral position", "torso modification δ: horizontal shift",
        "torso modification δ: rotation", "foot ZMPs x", "foot forces",
        "peak position, velocity and torque use per joint (1 = limit)",
        "id=\"verdict\" data-verdict=\"feasible_after_filtering\">Feasible after filtering<", "robot snapshots"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_EQ(html.find(">feasible_after_filtering<"), std::string::npos) << "the identifier is not the badge's text";
  EXPECT_EQ(html.find("Stopped before the loss"), std::string::npos);
  EXPECT_EQ(html.find("balance lost"), std::string::npos);
  EXPECT_EQ(html.find("http://") == std::string::npos || html.find("http://www.w3.org/2000/svg") != std::string::npos,
            true);
  // Self-contained: the viewer's data and its one inline script, nothing fetched (the policy forbids it).
  EXPECT_EQ(count(html, "<script"), 2u);
  EXPECT_EQ(count(html, "<script id=\"viewer_data\" type=\"application/json\">"), 1u);
  EXPECT_EQ(count(html, "<script>"), 1u);
  EXPECT_NE(html.find("content=\"default-src 'none'"), std::string::npos);
  for (const char* s : {"fetch(", "XMLHttpRequest", "WebSocket", "import(", "src=\""})
    EXPECT_EQ(html.find(s), std::string::npos) << s;
  EXPECT_NE(html.find("<canvas id=\"viewer_canvas\""), std::string::npos);
  EXPECT_NE(html.find("\"actor\":{\"count\":15"), std::string::npos);
  {  // The viewer's data decoded (deltas of whole mm) against our FK of the step at each frame's time.
    const size_t b = html.find("<script id=\"viewer_data\" type=\"application/json\">") + 49;
    const nlohmann::json D = nlohmann::json::parse(html.substr(b, html.find("</script>", b) - b));
    const Model& m = asimo().model;
    const int P = D["points"], n = static_cast<int>(D["time"].size());
    ASSERT_GE(P, m.nb);
    ASSERT_EQ(D["robot"].size(), static_cast<size_t>(n) * P * 3);
    std::vector<long> acc(static_cast<size_t>(P) * 3, 0);
    Data d(m);
    double worst = 0;
    for (int k = 0; k < n; ++k) {
      for (size_t c = 0; c < acc.size(); ++c) acc[c] += D["robot"][k * acc.size() + c].get<long>();
      const int i = static_cast<int>(std::lround((D["time"][k].get<double>() - r.time(0, 0)) * r.rate));
      forwardKinematics(m, d, r.q[i]);
      for (int body = 0; body < m.nb; ++body)
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(acc[3 * body + c] / 1000.0 - d.oMi[body].p(c)));
    }
    EXPECT_LE(worst, 0.0005 + 1e-12) << "m: the bodies as drawn vs the FK";
    EXPECT_EQ(n, static_cast<int>(std::floor((r.steps() - 1) / 8.0 + 1e-9)) + 1);  // 25 of 200 Hz
  }
  const auto figs = formats::reportFigures(asimo(), r, rep);
  // The ZMP over time with the support's extent along its axis: the true support filled, the shrunk one's bounds.
  for (const char* id : {"zmp_x", "zmp_y"}) {
    const std::string svg = figure(figs, id);
    EXPECT_EQ(count(svg, "<polygon class=\"band support\""), 1u) << id;
    EXPECT_EQ(count(svg, "<polyline class=\"band shrunk\""), 2u) << id;
  }
  // The torso modification δ is drawn from torso/delta: its lines are not flat (the filter moved the torso).
  EXPECT_GT(rep.max_torso_shift, 0.0);
  // Every time plot: the lead-in shaded, the clip's end marked.
  for (const char* id : kTimePlots) {
    const std::string svg = figure(figs, id);
    EXPECT_EQ(count(svg, "<rect class=\"shade lead-in\""), 1u) << id;
    EXPECT_EQ(count(svg, "<line class=\"mark end\" data-t=\"2.5000\""), 1u) << id;
    EXPECT_EQ(count(svg, "mark lost"), 0u) << id;
  }
  // Position, velocity and torque use per joint, with the 100 % line.
  EXPECT_EQ(count(html, "<rect class=\"bar pos") + count(html, "<rect class=\"bar rest"),
            asimo().model.nj + 2u);  // + the two legend entries
  EXPECT_EQ(count(html, "<rect class=\"bar vel"), asimo().model.nj + 1u);
  EXPECT_EQ(count(html, "<rect class=\"bar tor"), asimo().model.nj + 1u);
  EXPECT_NE(html.find("<line class=\"limit\""), std::string::npos);
  // Written for the browser test (tests/browser/).
  if (const char* out = std::getenv("MRAC_REPORT_OUT")) formats::writeFileAtomic(out, html);
}

// The actor's contact phases (issue 12): the sentence and one filled bar per stance phase, placed in
// output time over the clip's span; no strip when the report has none (a filter run on a given trajectory).
TEST(Outputs, HtmlReportDrawsTheActorsContactPhases) {
  const ClipResult r = runClip(1.0, 3.0);
  FeasibilityReport rep = assessFeasibility(asimo(), r, 0.015);
  EXPECT_EQ(formats::htmlReport(asimo(), r, rep, "no contacts").find("actor-contacts"), std::string::npos);
  rep.clip_start = 0.5;
  rep.clip_duration = 2.0;
  rep.actor_contacts = "the actor takes 1 step with the right foot and 0 with the left";
  rep.actor_stance[0] = {{0.0, 0.5}, {1.0, 2.0}};
  rep.actor_stance[1] = {{0.0, 2.0}};
  const std::string svg = figure(formats::reportFigures(asimo(), r, rep), "actor_contacts");
  EXPECT_EQ(count(svg, "<rect class=\"stance\""), 3u);
  // x = L + (W − L − R) t / span: the right foot's second stance starts at half the 600 px bar.
  EXPECT_NE(svg.find("<rect class=\"stance\" x=\"360.0\""), std::string::npos) << svg;
  EXPECT_NE(svg.find(">0.5</text>"), std::string::npos) << "the axis in output time, from clip_start";
  const std::string html = formats::htmlReport(asimo(), r, rep, "contacts");
  EXPECT_NE(html.find("Contact phases: the actor takes 1 step"), std::string::npos);
}

// A clip that lost balance and was stopped before the loss: its badge, the loss and the stop marked on
// every time plot, the caption saying that past usable_until the output is the stop.
TEST(Outputs, HtmlReportMarksTheStopAndTheLoss) {
  ClipResult r = runClip(1.0, 3.0);
  r.lead_in = 0.5, r.clip_end = 2.0;
  FeasibilityReport lost = assessFeasibility(asimo(), r, 0.015);
  lost.reference_duration = 4.0;
  markLost(lost, 3.4, "the torso would have to move beyond its offset limit");
  FeasibilityReport rep = assessFeasibility(asimo(), r, 0.015);
  markStopped(rep, lost, 2.0);
  const std::string html = formats::htmlReport(asimo(), r, rep, "stopped");
  EXPECT_NE(html.find("id=\"verdict\" data-verdict=\"infeasible\">Infeasible<"), std::string::npos);
  EXPECT_NE(html.find("id=\"stopped\" data-stopped=\"true\">Stopped before the loss<"), std::string::npos);
  EXPECT_EQ(count(html, "past it the output, and the reference drawn, is the stop"), 3u) << "ZMP, torso, feet";
  const auto figs = formats::reportFigures(asimo(), r, rep);
  for (const char* id : kTimePlots) {
    const std::string svg = figure(figs, id);
    EXPECT_EQ(count(svg, "<line class=\"mark lost\" data-t=\"3.4000\""), 1u) << id;
    EXPECT_EQ(count(svg, ">balance lost</text>"), 1u) << id;
    EXPECT_EQ(count(svg, "<line class=\"mark usable\" data-t=\"2.0000\""), 1u) << id;
    EXPECT_EQ(count(svg, "mark end"), 0u) << id << ": the stop is where the clip ends";
    EXPECT_EQ(count(svg, "<rect class=\"shade lead-in\""), 1u) << id;
  }
  // Lost and not stopped: the output ends at the loss, still moving.
  FeasibilityReport moving = assessFeasibility(asimo(), r, 0.015);
  moving.reference_duration = 4.0;
  markLost(moving, 2.9, "x");
  const std::string page = formats::htmlReport(asimo(), r, moving, "moving");
  EXPECT_EQ(page.find("Stopped before the loss"), std::string::npos);
  EXPECT_NE(page.find("The output ends where the filter lost balance, at t = 2.90 s"), std::string::npos);
  EXPECT_EQ(
      count(figure(formats::reportFigures(asimo(), r, moving), "zmp_x"), "<line class=\"mark lost\" data-t=\"2.9000\""),
      1u);
  // Written for the browser test (tests/browser/), beside the page of HtmlReportHasEveryPlot.
  if (const char* out = std::getenv("MRAC_REPORT_OUT")) {
    std::string path = out;
    path.insert(path.rfind(".html"), "_stopped");
    formats::writeFileAtomic(path, html);
  }
}

// Fingers rest at their lower bound in ASIMO's standing posture (lower 0, standing 0): that is not a
// limit reached. They are marked, and left out of the peak position use (the JSON's too).
TEST(Outputs, JointsRestingAtALimitByDesignAreNotAtTheirLimit) {
  const Robot& robot = asimo();
  const ClipResult r = runClip(1.0, 1.0);
  const FeasibilityReport rep = assessFeasibility(robot, r, 0.015);
  int resting = 0;
  for (const JointUse& u : rep.joints) {
    const int j = robot.model.jointIndex(u.name);
    const double qs = robot.standing_q(7 + j);
    const bool at_bound = qs == robot.model.lower[j] || qs == robot.model.upper[j];
    EXPECT_EQ(u.rests_at_limit, at_bound) << u.name;
    resting += u.rests_at_limit;
    if (!u.rests_at_limit) EXPECT_LE(u.position, rep.peak.position) << u.name;
  }
  EXPECT_GE(resting, 2) << "ASIMO's fingers";
  const JointUse& fingers = rep.joints[robot.model.jointIndex("r_hand_fingers")];
  EXPECT_TRUE(fingers.rests_at_limit);
  EXPECT_NEAR(fingers.position, 1.0, 1e-9) << "at its bound all along";
  EXPECT_LT(rep.peak.position, 1.0) << "the peak is not the fingers' rest";
  const auto j = nlohmann::json::parse(formats::reportJson(rep, "c", "asimo"));
  EXPECT_DOUBLE_EQ(j["limit_use"]["peak_position"].get<double>(), rep.peak.position);
  for (const std::string& why : rep.reasons) EXPECT_EQ(why.find("position limit"), std::string::npos) << why;
  const std::string html = formats::htmlReport(robot, r, rep, "fingers");
  EXPECT_EQ(count(html, "data-rests-at-limit=\"true\""), static_cast<size_t>(resting));
  EXPECT_NE(html.find("data-joint=\"r_hand_fingers\" data-rests-at-limit=\"true\""), std::string::npos);
  EXPECT_GE(count(html, "rests at its limit (standing posture)"), 2u * resting);  // chart and table
  // Past its bound it is a limit reached again.
  Robot tight = robot;
  const int w = tight.model.jointIndex("r_shoulder_pitch");
  tight.standing_q(7 + w) = tight.model.lower[w] =
      robot.standing_q(7 + w);  // standing at its bound, the wave goes below it
  const FeasibilityReport t = assessFeasibility(tight, r, 0.015);
  EXPECT_FALSE(t.joints[w].rests_at_limit);
  EXPECT_GT(t.peak.position, 1.0);
}

// Limit reasons stay short: per kind the 3 worst joints, the rest counted (every joint is in limit_use).
TEST(Outputs, LimitReasonsNameTheThreeWorstJoints) {
  Robot weak = asimo();
  for (auto& e : weak.model.effort_limit) e = 1e-3;
  for (auto& v : weak.model.velocity_limit) v = 1e-3;
  const ClipResult r = runClip(1.0, 1.0);
  const FeasibilityReport w = assessFeasibility(weak, r, 0.015);
  ASSERT_EQ(w.verdict, Verdict::Infeasible);
  for (const char* kind : {"torque", "velocity"}) {
    std::vector<const JointUse*> over;
    for (const JointUse& u : w.joints)
      if ((std::string(kind) == "torque" ? u.torque : u.velocity) > 1) over.push_back(&u);
    ASSERT_GT(over.size(), 3u) << kind;
    std::vector<std::string> found;
    for (const std::string& why : w.reasons)
      if (why.find(std::string(kind) + " limit") != std::string::npos) found.push_back(why);
    ASSERT_EQ(found.size(), 1u) << kind << ": one reason per kind";
    const std::string& why = found.front();
    EXPECT_NE(why.find(std::to_string(over.size()) + " joints exceed their " + kind + " limit: "), std::string::npos)
        << why;
    EXPECT_NE(why.find(" and " + std::to_string(over.size() - 3) + " more joint"), std::string::npos) << why;
    int named = 0;
    for (const JointUse* u : over) named += why.find(" " + u->name + " ") != std::string::npos;
    EXPECT_EQ(named, 3) << why;
    // The worst is named first.
    const JointUse* worst = *std::max_element(over.begin(), over.end(), [&](const JointUse* a, const JointUse* b) {
      return std::string(kind) == "torque" ? a->torque < b->torque : a->velocity < b->velocity;
    });
    EXPECT_NE(why.find("limit: " + worst->name + " "), std::string::npos) << why;
  }
  EXPECT_LE(w.reasons.size(), 6u);
  const auto j = nlohmann::json::parse(formats::reportJson(w, "c", "asimo"));
  EXPECT_EQ(j["limit_use"]["joints"].size(), static_cast<size_t>(asimo().model.nj))
      << "the full table stays in the JSON";
}

// The batch index shows the verdicts in words too, the identifier in data-verdict.
TEST(Outputs, HtmlIndexShowsVerdictsInWords) {
  std::vector<formats::IndexEntry> e(4);
  e[0].clip = "a", e[0].verdict = Verdict::FeasibleAsIs;
  e[1].clip = "b", e[1].verdict = Verdict::FeasibleAfterFiltering;
  e[2].clip = "c", e[2].verdict = Verdict::Infeasible;
  e[3].clip = "d", e[3].failed = true, e[3].summary = "unreadable";
  const std::string html = formats::htmlIndex(e, "batch");
  for (const char* s : {"data-verdict=\"feasible_as_is\">Feasible as is<",
                        "data-verdict=\"feasible_after_filtering\">Feasible after filtering<",
                        "data-verdict=\"infeasible\">Infeasible<", "data-verdict=\"failed\">Failed<"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  for (const char* s : {">feasible_as_is<", ">feasible_after_filtering<", ">infeasible<", ">failed<"})
    EXPECT_EQ(html.find(s), std::string::npos) << s;
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}
// The points of the first polyline drawn with `stroke` in an SVG.
std::vector<std::string> polylinePoints(const std::string& svg, const std::string& stroke) {
  const size_t at = svg.find("<polyline fill=\"none\" stroke=\"" + stroke + "\"");
  EXPECT_NE(at, std::string::npos) << stroke;
  if (at == std::string::npos) return {};
  const size_t p = svg.find("points=\"", at) + 8, e = svg.find('"', p);
  std::vector<std::string> pts;
  std::istringstream in(svg.substr(p, e - p));
  for (std::string xy; in >> xy;) pts.push_back(xy);
  return pts;
}
}  // namespace

// Issue 18: the page of a long clip draws a bounded number of points per plot (min and max per pixel
// column), whatever the clip's length, and keeps a one-step peak that a stride would skip.
TEST(Outputs, LongClipPlotsAreBoundedAndKeepTheirPeaks) {
  std::vector<std::pair<std::string, std::string>> figs[2];
  size_t page[2];
  for (int k = 0; k < 2; ++k) {
    ClipResult r = runClip(1.0, k ? 40.0 : 20.0);
    r.lead_in = 0.5, r.clip_end = r.steps() / r.rate - 1.0;
    ASSERT_GT(r.steps(), 3500);
    r.torso_desired.data[2001 * r.torso_desired.cols + 0] += 1.0;  // one step, an odd index: 1 m above everything else
    const FeasibilityReport rep = assessFeasibility(asimo(), r, 0.015);
    figs[k] = formats::reportFigures(asimo(), r, rep);
    const std::string html = formats::htmlReport(asimo(), r, rep, "long");
    page[k] = html.size();
    // The viewer's frames: 25 a second, at most 600 (40 s: sampled sparser).
    const size_t at = html.find("<section id=\"viewer\" data-frames=\"");
    ASSERT_NE(at, std::string::npos);
    const int frames = std::stoi(html.substr(at + 34));
    EXPECT_EQ(frames, k ? 600 : static_cast<int>(std::floor((r.steps() - 1) / 8.0 + 1e-9)) + 1) << r.steps();
    // The peak is the plot's highest value: y at the top of the plotted range (8 % padding above it).
    const std::vector<std::string> desired = polylinePoints(figure(figs[k], "torso_x"), "#555");
    EXPECT_NE(std::find_if(desired.begin(), desired.end(),
                           [](const std::string& xy) { return xy.substr(xy.find(',')) == ",41.0"; }),
              desired.end())
        << "the one-step peak is drawn";
    for (const char* id : kTimePlots) {
      const std::string svg = figure(figs[k], id);
      for (size_t p = svg.find("points=\""); p != std::string::npos; p = svg.find("points=\"", p + 1))
        EXPECT_LE(static_cast<size_t>(std::count(svg.begin() + p, svg.begin() + svg.find('"', p + 8), ' ')), 4u * 560)
            << id << ": at most first, last, min and max per pixel column";
      EXPECT_EQ(count(svg, "<rect class=\"shade lead-in\""), 1u) << id;
      EXPECT_EQ(count(svg, "<line class=\"mark end\""), 1u) << id;
    }
    for (const char* id : {"zmp_x", "zmp_y"}) {
      EXPECT_GE(count(figure(figs[k], id), "<polygon class=\"band support\""), 1u) << id;
      EXPECT_GE(count(figure(figs[k], id), "<polyline class=\"band shrunk\""), 2u) << id;
    }
  }
  // Twice the clip, about the same page (the snapshots and the number labels differ a little).
  EXPECT_LT(static_cast<double>(page[1]), 1.15 * static_cast<double>(page[0])) << page[0] << " vs " << page[1];
}

// Issue 18: the page of a long record draws a selection of its rows (formats::pageRecord), bounded
// whatever the length; in each bucket of steps every plotted series keeps its smallest and largest
// value, a gap (NaN) keeps the steps around it, and the viewer's and the snapshots' steps are there.
TEST(Outputs, PageRowsOfALongRecordKeepEachBucketsExtremes) {
  ClipResult r = runClip(1.0, 60.0);
  const int n = r.steps();
  ASSERT_GT(n, formats::kPageAllSteps);
  r.torso_desired.data[4001 * r.torso_desired.cols + 1] -= 2.0;  // a one-step dip
  for (int k = 7000; k < 7010; ++k) r.zmp_output.data[k * 3 + 0] = NAN;  // a gap
  const formats::PageRecord p = formats::pageRecord(r);
  EXPECT_EQ(p.steps, n);
  ASSERT_EQ(p.rows.steps(), static_cast<int>(p.step.size()));
  EXPECT_LT(p.rows.steps(), n / 2) << "a selection";
  EXPECT_TRUE(std::is_sorted(p.step.begin(), p.step.end()));
  for (int i = 0; i < p.rows.steps(); ++i) {  // each row the record's at its step
    ASSERT_EQ(p.rows.time(i, 0), r.time(p.step[i], 0));
    ASSERT_EQ(p.rows.q[i], r.q[p.step[i]]);
    const VecX a = p.rows.support[i], b = r.support[p.step[i]];  // NaN padded: compared bit for bit
    ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * a.size()), 0);
  }
  const int bucket = (n + formats::kPageBuckets - 1) / formats::kPageBuckets;
  struct Plotted {
    const Table *whole, *kept;
    int col;
  };
  const Plotted series[] = {{&r.zmp_output, &p.rows.zmp_output, 0},
                            {&r.zmp_output, &p.rows.zmp_output, 1},
                            {&r.torso_desired, &p.rows.torso_desired, 1},
                            {&r.delta, &p.rows.delta, 3},
                            {&r.delta, &p.rows.delta, 4},
                            {&r.foot_force[0], &p.rows.foot_force[0], 2}};
  for (const auto& [whole, kept, c] : series) {
    std::map<int, std::pair<double, double>> a, b;  // bucket → (min, max) of the finite values
    auto add = [](std::map<int, std::pair<double, double>>& m, int bk, double x) {
      if (!std::isfinite(x)) return;
      auto [it, fresh] = m.emplace(bk, std::pair{x, x});
      if (!fresh) it->second = {std::min(it->second.first, x), std::max(it->second.second, x)};
    };
    for (int k = 0; k < n; ++k) add(a, k / bucket, (*whole)(k, c));
    for (int i = 0; i < kept->rows(); ++i) add(b, p.step[i] / bucket, (*kept)(i, c));
    EXPECT_TRUE(a == b) << "column " << c;
  }
  auto has = [&](int k) { return std::binary_search(p.step.begin(), p.step.end(), k); };
  EXPECT_TRUE(has(4001));
  EXPECT_TRUE(has(6999) && has(7000) && has(7009) && has(7010)) << "the gap's ends";
  for (int k : formats::viewerSteps(n, r.rate)) EXPECT_TRUE(has(k)) << k;
  ASSERT_FALSE(p.snapshot_times.empty());
  EXPECT_TRUE(p.snapshot_times == formats::defaultSnapshotTimes(r));
  // Twice the record, about as many rows (bounded by the buckets, not the length).
  const formats::PageRecord twice = formats::pageRecord(runClip(1.0, 120.0));
  EXPECT_LT(twice.rows.steps(), 1.3 * p.rows.steps()) << p.rows.steps() << " rows for " << n << " steps";
}

// The trajectory JSON is streamed, not built as a document: its text is still the document's dump
// (keys sorted, json's number format, null for NaN).
TEST(Outputs, TrajectoryJsonIsTheDocumentsDump) {
  ClipResult r = runClip(1.0, 0.5);
  r.tau.data[3] = NAN;
  r.mode.data[0] = 2.0;
  const std::string text = formats::trajectoryJson(asimo().model, r);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(text, j.dump(-1) + "\n");
  EXPECT_EQ(j.at("q").size(), static_cast<size_t>(r.steps()));
  EXPECT_TRUE(j.at("tau")[0][3].is_null());
  EXPECT_EQ(j.at("feet").at("left").at("force").size(), static_cast<size_t>(r.steps()));
  const fs::path dir = tempDir("trajectory_json");
  formats::writeTrajectoryJsonFile((dir / "t.trajectory.json").string(), asimo().model, r);
  EXPECT_EQ(slurp((dir / "t.trajectory.json").string()), text);
  fs::remove_all(dir);
}

// A streamed output is in place only when committed; abandoned, neither it nor its temporary stays.
TEST(Outputs, StreamedOutputIsInPlaceOnlyWhenCommitted) {
  const fs::path dir = tempDir("streamed");
  const std::string path = (dir / "x.csv").string();
  std::string big(200000, 'a');  // more than the buffer
  {
    formats::AtomicTextFile f(path);
    f.write(big);
    EXPECT_TRUE(fs::exists(formats::tempName(path)));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(formats::tempName(path)));
  {
    formats::AtomicTextFile f(path);
    f.write(big);
    f.stream() << 1.5 << "\n";
    f.commit();
  }
  EXPECT_EQ(slurp(path), big + "1.5\n");
  EXPECT_FALSE(fs::exists(formats::tempName(path)));
  try {
    formats::AtomicTextFile f("/nonexistent_mrac_dir/out.csv");
    FAIL() << "no error";
  } catch (const formats::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_mrac_dir/out.csv"), std::string::npos);
  }
  fs::remove_all(dir);
}
