// Outputs of one clip: HDF5 datasets and shapes (read back with the HDF5 library), the feasibility
// verdict against the numbers, JSON, atomic writes, SHA-256.
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"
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
    rec.record(t, f.step(s.q, s.v, s.a), s.q, s.v);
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
  EXPECT_EQ(formats::sha256Hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Outputs, Hdf5HasEveryDatasetWithTheRightShape) {
  const ClipResult r = runClip(1.0, 1.0);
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
  EXPECT_EQ(T, 200u);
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
  for (const char* n : {"status/mode", "status/flight", "status/distribution", "status/f_t_norm", "feet/right/moment_z"})
    EXPECT_EQ(shapeOf(f, n), S({T})) << n;
  EXPECT_EQ(shapeOf(f, "robot_trajectory/q"), S({T, static_cast<hsize_t>(m.nj)}));
  EXPECT_EQ(shapeOf(f, "robot_trajectory/v"), S({T, static_cast<hsize_t>(m.nj)}));
  for (const char* a : {"mrac_version", "robot", "urdf_sha256", "rate", "quaternion_convention", "parameters", "report"})
    EXPECT_GT(H5Aexists(f, a), 0) << a;
  // The datasets are chunked and compressed.
  const hid_t d = H5Dopen2(f, "q", H5P_DEFAULT);
  const hid_t pl = H5Dget_create_plist(d);
  EXPECT_EQ(H5Pget_layout(pl), H5D_CHUNKED);
  EXPECT_GE(H5Pget_nfilters(pl), 1);
  H5Pclose(pl);
  H5Dclose(d);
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

TEST(Outputs, HtmlReportHasEveryPlot) {
  const ClipResult r = runClip(1.0, 3.0);
  const FeasibilityReport rep = assessFeasibility(asimo(), r, 0.015);
  ASSERT_EQ(rep.verdict, Verdict::FeasibleAfterFiltering);
  const std::string html = formats::htmlReport(asimo(), r, rep, "synthetic reach");
  for (const char* s : {"ZMP and support from above", "ZMP x (fore/aft) over time", "ZMP y (lateral) over time",
                        "torso fore/aft position", "torso lateral position", "foot ZMPs x", "foot forces",
                        "torque use per joint", "id=\"verdict\">feasible_after_filtering<", "robot snapshots"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_EQ(html.find("http://") == std::string::npos || html.find("http://www.w3.org/2000/svg") != std::string::npos, true);
  EXPECT_EQ(html.find("<script"), std::string::npos);  // self-contained, no script
  // Written for the browser test (tests/browser/).
  if (const char* out = std::getenv("MRAC_REPORT_OUT")) formats::writeFileAtomic(out, html);
}
