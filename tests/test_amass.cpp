// AMASS / SMPL-family .npz motions (formats/mrac/formats/smpl_reader.hpp, npz_reader.hpp): a
// synthetic SMPL-H body model and motions written by numpy (tests/tools/smpl_fixture.py: compressed
// and stored members, uint32 and int64 kintree tables, float64 and float32 arrays, the AMASS `poses`
// layout and the SMPL-X split keys), the joints checked against the script's own numpy FK; the .npy
// dtypes numpy writes; round trip of the project's npz writer; the errors for wrong files; the
// retargeting table; `mrac run` and `mrac batch` end to end.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/npz_reader.hpp"
#include "mrac/formats/npz_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/formats/smpl_reader.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace mrac;
using mrac::test::fileText;
using mrac::test::shell;

namespace {

// FK of the same numbers two ways, in double: rounding only (joints are ~1 m from the origin).
constexpr double kFkTolerance = 1e-12;  // m

// The fixture folder, written once by tests/tools/smpl_fixture.py; empty when no numpy.
const fs::path& fixture() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("mrac_amass_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    std::string log;
    if (shell("/usr/bin/python3 -c 'import numpy'") != 0) return fs::path();
    if (shell("/usr/bin/python3 " MRAC_SOURCE_DIR "/tests/tools/smpl_fixture.py " + d.string(), &log) != 0)
      throw std::runtime_error("smpl_fixture.py failed: " + log);
    return d;
  }();
  struct Remover {
    fs::path dir;
    ~Remover() {
      if (!dir.empty()) fs::remove_all(dir);
    }
  };
  static const Remover remover{dir};
  return dir;
}

#define MRAC_REQUIRE_FIXTURE(dir)                                                                  \
  const fs::path dir = fixture();                                                                  \
  if (dir.empty())                                                                                 \
  GTEST_SKIP() << "/usr/bin/python3 with numpy not found (Debian: apt-get install python3-numpy, " \
                  "scripts/deps.sh installs it): the fixture cannot be written"

std::vector<Vec3> expectedJoints(const fs::path& file) {
  std::ifstream in(file);
  std::vector<Vec3> v;
  double x, y, z;
  while (in >> x >> y >> z) v.emplace_back(x, y, z);
  return v;
}

// The largest distance between the reader's FK and numpy's, every frame and joint.
double fkError(const SkeletonMotion& m, const std::vector<Vec3>& expected) {
  const size_t nj = m.joints.size();
  EXPECT_EQ(expected.size(), static_cast<size_t>(m.num_frames) * nj);
  double worst = 0;
  std::vector<Pose> X;
  for (int f = 0; f < m.num_frames && (f + 1) * nj <= expected.size(); ++f) {
    skeletonForwardKinematics(m, f, X);
    for (size_t j = 0; j < nj; ++j) worst = std::max(worst, (X[j].p - expected[f * nj + j]).norm());
  }
  return worst;
}

SkeletonMotion readNpz(const fs::path& motion, const fs::path& model) {
  formats::ClipReadOptions o;
  o.body_model = model.string();
  return formats::readClip(motion.string(), o);
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Amass, JointsMatchNumpyForCompressedStoredAndSplitFiles) {
  MRAC_REQUIRE_FIXTURE(dir);
  const std::vector<Vec3> expected = expectedJoints(dir / "expected.txt");
  ASSERT_EQ(expected.size(), 45u * 52u);
  for (const char* motion : {"motion.npz", "motion_stored.npz", "motion_split.npz"}) {
    const SkeletonMotion m = readNpz(dir / motion, dir / "model.npz");
    EXPECT_EQ(m.jointCount(), 52) << motion;
    EXPECT_EQ(m.num_frames, 45);
    EXPECT_DOUBLE_EQ(m.rate, 60.0);
    EXPECT_EQ(m.units.up, UpAxis::Z);
    EXPECT_EQ(m.joints[21].name, "right_wrist");
    EXPECT_EQ(m.joints[51].name, "right_thumb3");
    const double err = fkError(m, expected);
    EXPECT_LT(err, kFkTolerance) << motion;
    std::printf("%s: largest joint difference to numpy %.3g m\n", motion, err);
  }
  // The float32 model with an int64 kintree table: the same against numpy's FK of the rounded arrays.
  const double err =
      fkError(readNpz(dir / "motion.npz", dir / "model_i64.npz"), expectedJoints(dir / "expected_f32.txt"));
  EXPECT_LT(err, kFkTolerance);
}

TEST(Amass, ModelIsReducedToItsJoints) {
  MRAC_REQUIRE_FIXTURE(dir);
  const formats::SmplModel m = formats::readSmplModelFile((dir / "model.npz").string());
  EXPECT_EQ(m.family, "SMPL-H");
  EXPECT_EQ(m.num_vertices, 156);
  EXPECT_EQ(m.num_shapes, 16);
  EXPECT_EQ(m.parents[0], -1);  // 4294967295 in the uint32 table
  EXPECT_EQ(m.parents[22], 20);  // the first left finger joint on the left wrist
  // J_rest(0) = J_regressor · v_template: regressed rows of the model's own vertices.
  const formats::NpzArchive a = formats::NpzArchive::fromFile((dir / "model.npz").string());
  const formats::NpyArray vt = a.array("v_template"), jr = a.array("J_regressor");
  const Eigen::MatrixXd J0 = formats::smplRestJoints(m, Eigen::VectorXd::Zero(16));
  for (int j : {0, 7, 21, 51}) {
    Vec3 p = Vec3::Zero();
    for (int v = 0; v < 156; ++v)
      p += jr.numbers[static_cast<size_t>(j * 156 + v)] * Vec3(vt.numbers[static_cast<size_t>(3 * v)],
                                                               vt.numbers[static_cast<size_t>(3 * v + 1)],
                                                               vt.numbers[static_cast<size_t>(3 * v + 2)]);
    EXPECT_LT((Vec3(J0.row(j).transpose()) - p).norm(), 1e-15) << j;
  }
}

// The dtypes numpy writes, as np.savez stores them (dtypes.npz: little and big endian, Fortran order,
// strings, a scalar).
TEST(Amass, NpyDtypesAsNumpyWritesThem) {
  MRAC_REQUIRE_FIXTURE(dir);
  const formats::NpzArchive a = formats::NpzArchive::fromFile((dir / "dtypes.npz").string());
  const formats::NpyArray f4 = a.array("f4");
  EXPECT_EQ(f4.shapeText(), "(2, 3)");
  EXPECT_EQ(f4.numbers, (std::vector<double>{0, 0.25, 0.5, 0.75, 1.0, 1.25}));
  const formats::NpyArray be = a.array("be_fortran");  // '>f8', fortran_order True, C order out
  EXPECT_EQ(be.descr, ">f8");
  EXPECT_EQ(be.numbers, (std::vector<double>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(a.array("i2").numbers, (std::vector<double>{-3, 7}));
  EXPECT_EQ(a.array("i8").numbers, (std::vector<double>{-1099511627776.0}));
  EXPECT_EQ(a.array("u4").numbers, (std::vector<double>{4294967295.0}));
  EXPECT_EQ(a.array("u1").numbers, (std::vector<double>{255}));
  EXPECT_EQ(a.array("b1").numbers, (std::vector<double>{1, 0}));
  EXPECT_EQ(a.array("U").strings, (std::vector<std::string>{"male", "\xc3\xa9t\xc3\xa9"}));
  EXPECT_EQ(a.array("S").strings, (std::vector<std::string>{"xy"}));
  const formats::NpyArray scalar = a.array("scalar");
  EXPECT_EQ(scalar.shapeText(), "()");
  EXPECT_EQ(scalar.numbers, (std::vector<double>{3.5}));
}

// The project's writer (stored members, '<f8' and '<U') read back by the reader.
TEST(Amass, ProjectNpzWriterRoundTrip) {
  const fs::path p = fs::temp_directory_path() / ("mrac_amass_rt_" + std::to_string(::getpid()) + ".npz");
  formats::NpzWriter w;
  const std::vector<double> x = {1.5, -2.0, 1e-300, 3.0, 4.0, 5.0};
  w.add("x", {2, 3}, x.data());
  w.addScalar("s", 60.0);
  w.addStrings("names", {"pelvis", "\xc3\xa9"});
  w.write(p.string());
  const formats::NpzArchive a = formats::NpzArchive::fromFile(p.string());
  EXPECT_EQ(a.names(), (std::vector<std::string>{"x", "s", "names"}));
  EXPECT_EQ(a.array("x").numbers, x);
  EXPECT_EQ(a.array("x").shapeText(), "(2, 3)");
  EXPECT_EQ(a.array("s").numbers, (std::vector<double>{60.0}));
  EXPECT_EQ(a.array("names").strings, (std::vector<std::string>{"pelvis", "\xc3\xa9"}));
  // A flipped data byte: the CRC-32 names the damage.
  std::string bytes = fileText(p);
  const size_t at = bytes.find(std::string("p\0\0\0e\0\0\0l", 9));  // '<U6': UTF-32LE
  ASSERT_NE(at, std::string::npos);
  bytes[at] ^= 0x01;  // 'p' → 'q'
  fs::remove(p);
  const formats::NpzArchive damaged = formats::NpzArchive::fromBytes(bytes, "damaged.npz");
  EXPECT_EQ(errorOf([&] { damaged.array("x"); }), "(no error)");  // the other members are intact
  EXPECT_NE(errorOf([&] { damaged.array("names"); }).find("CRC-32 mismatch"), std::string::npos);
}

// Wrong files: the missing key or the bad shape named, the body model and the motion told apart.
TEST(Amass, WrongFilesNameTheKeyOrTheShape) {
  MRAC_REQUIRE_FIXTURE(dir);
  const fs::path model = dir / "model.npz";
  auto write = [&](const std::string& name, const std::function<void(formats::NpzWriter&)>& fill) {
    formats::NpzWriter w;
    fill(w);
    w.write((dir / name).string());
    return dir / name;
  };
  const std::vector<double> zeros(5 * 156, 0.0), betas(16, 0.0);
  auto motion = [&](formats::NpzWriter& w, bool trans, size_t pose_cols, size_t nbetas) {
    w.add("poses", {5, pose_cols}, zeros.data());
    if (trans) w.add("trans", {5, 3}, zeros.data());
    w.add("betas", {nbetas}, std::vector<double>(nbetas, 0.0).data());
    w.addScalar("mocap_framerate", 30);
  };
  auto err = [&](const fs::path& m, const fs::path& b) { return errorOf([&] { readNpz(m, b); }); };
  EXPECT_NE(err(write("no_trans.npz", [&](auto& w) { motion(w, false, 156, 16); }), model).find("no 'trans'"),
            std::string::npos);
  const std::string narrow = err(write("narrow.npz", [&](auto& w) { motion(w, true, 10, 16); }), model);
  EXPECT_NE(narrow.find("'poses'"), std::string::npos) << narrow;
  EXPECT_NE(narrow.find("(5, 10)"), std::string::npos) << narrow;
  const std::string many = err(write("betas.npz", [&](auto& w) { motion(w, true, 156, 20); }), model);
  EXPECT_NE(many.find("betas have 20 values"), std::string::npos) << many;
  const std::string no_rate = err(write("norate.npz",
                                        [&](auto& w) {
                                          w.add("poses", {5, 156}, zeros.data());
                                          w.add("trans", {5, 3}, zeros.data());
                                          w.add("betas", {16}, betas.data());
                                        }),
                                  model);
  EXPECT_NE(no_rate.find("no 'mocap_framerate'"), std::string::npos) << no_rate;
  EXPECT_NE(no_rate.find("its arrays: poses, trans, betas"), std::string::npos) << no_rate;
  // The model given as the motion, the motion as the model, no model at all.
  EXPECT_NE(err(model, model).find("a body model"), std::string::npos);
  EXPECT_NE(err(dir / "motion.npz", dir / "motion.npz").find("a motion"), std::string::npos);
  EXPECT_NE(errorOf([&] { formats::readClip((dir / "motion.npz").string()); }).find("--body-model"), std::string::npos);
  // A model without a key, a model with a bad shape.
  const std::string no_reg = errorOf([&] {
    formats::readSmplModelFile(write("noreg.npz", [&](auto& w) {
                                 w.add("v_template", {52, 3}, zeros.data());
                               }).string());
  });
  EXPECT_NE(no_reg.find("no 'J_regressor'"), std::string::npos) << no_reg;
  const std::string bad_kt = errorOf([&] {
    formats::readSmplModelFile(write("badkt.npz", [&](auto& w) {
                                 w.add("v_template", {52, 3}, zeros.data());
                                 w.add("J_regressor", {52, 52}, std::vector<double>(52 * 52, 0.0).data());
                                 w.add("shapedirs", {52, 3, 1}, zeros.data());
                                 w.add("kintree_table", {3, 52}, zeros.data());
                               }).string());
  });
  EXPECT_NE(bad_kt.find("'kintree_table'"), std::string::npos) << bad_kt;
  EXPECT_NE(bad_kt.find("expected shape (2, 52), got (3, 52)"), std::string::npos) << bad_kt;
  // Not a zip, a truncated archive.
  std::ofstream(dir / "text.npz") << "hello";
  EXPECT_NE(err(dir / "text.npz", model).find("not a zip archive"), std::string::npos);
  const std::string z = fileText(dir / "motion.npz");
  std::ofstream(dir / "cut.npz", std::ios::binary) << z.substr(0, z.size() / 2);
  EXPECT_NE(err(dir / "cut.npz", model).find("not a zip archive"), std::string::npos);
}

// The SMPL joints take the "smpl" naming table; AMASS's Z up is the axis used.
TEST(Amass, RetargetsWithTheSmplTable) {
  MRAC_REQUIRE_FIXTURE(dir);
  const Robot robot = formats::loadRobot(formats::defaultRobot());
  const RetargetModel rm = makeRetargetModel(readNpz(dir / "motion.npz", dir / "model.npz"), robot);
  EXPECT_EQ(rm.naming, "smpl");
  EXPECT_EQ(rm.up, UpAxis::Z);
  EXPECT_EQ(rm.up_origin, "recorded");
}

// `mrac run x.npz --body-model m.npz` end to end, and `mrac batch` on a folder of .npz motions with
// the model among them (skipped, named in the summary); the model's hash is in the parameters.
TEST(Amass, RunAndBatchEndToEnd) {
  MRAC_REQUIRE_FIXTURE(dir);
  const std::string bin = MRAC_BINARY;
  std::string log;
  const fs::path out = dir / "out";
  const int rc = shell(bin + " run " + (dir / "motion.npz").string() + " --body-model " + (dir / "model.npz").string() +
                           " -o " + out.string(),
                       &log);
  EXPECT_TRUE(rc == 0 || rc == 5) << log;  // feasible or not: the clip went through
  ASSERT_TRUE(fs::exists(out / "motion.report.json")) << log;
  const nlohmann::json report = nlohmann::json::parse(fileText(out / "motion.report.json"));
  const std::string params = report.dump();
  EXPECT_NE(params.find("body_model_sha256"), std::string::npos);
  const fs::path bout = dir / "bout";
  const int brc = shell(bin + " batch " + (dir / "walk").string() + " --body-model " +
                            (dir / "walk" / "model.npz").string() + " -o " + bout.string() + " --jobs 1",
                        &log);
  EXPECT_TRUE(brc == 0 || brc == 5) << log;
  const std::string summary = fileText(bout / "summary.json");
  EXPECT_NE(summary.find("the body model (--body-model), not a clip"), std::string::npos) << summary.substr(0, 2000);
  EXPECT_TRUE(fs::exists(bout / "a_walk.report.json")) << log;
  EXPECT_TRUE(fs::exists(bout / "b_walk.report.json")) << log;
}
