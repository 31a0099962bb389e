// Issue 14 item 4: mrac export (formats/export.hpp). The demo clip's output exported by the built binary
// and read back by independent readers: numpy for the .npz (the GMR keys against the HDF5 and our
// forward kinematics), MuJoCo for the mujoco export (its body positions and velocities from the
// exported qpos / qvel against ours, the feet on its floor), PyYAML for the ROS 2 YAML; --fps resampling
// exact at the recorded samples; bad inputs refused naming the file; outputs written atomically.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "fuzz/h5_mutate.hpp"
#include "mrac/configuration.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/export.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/npz_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"
#include "test_util.hpp"
#if MRAC_TEST_WITH_MUJOCO
#include "mrac/verify/replay.hpp"
#include "mujoco_util.hpp"
#endif

namespace fs = std::filesystem;
using namespace mrac;
using nlohmann::json;

namespace {

using mrac::test::fileText;
using mrac::test::shell;

int runMrac(const std::string& args, std::string* output = nullptr) {
  return shell(std::string(MRAC_BINARY) + " " + args, output);
}

// The Python with numpy / yaml: Debian's (/usr/bin/python3, where python3-numpy installs), else the
// first on PATH. Empty when none imports `module`.
std::string pythonWith(const std::string& module) {
  for (const char* py : {"/usr/bin/python3", "python3"})
    if (shell(std::string(py) + " -c 'import " + module + "'") == 0) return py;
  return "";
}

// The demo clip run once for every test: its output folder and .h5.
struct Demo {
  fs::path dir, h5;
  formats::ClipFile file;
  Robot robot;
};
const Demo& demo() {
  static const Demo d = [] {
    Demo x;
    x.dir = fs::temp_directory_path() / ("mrac_export_" + std::to_string(::getpid()));
    fs::remove_all(x.dir);
    fs::create_directories(x.dir);
    std::string log;
    const int rc = runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh -o " + x.dir.string(), &log);
    if (rc != 0) throw std::runtime_error("mrac run failed (" + std::to_string(rc) + "): " + log);
    x.h5 = x.dir / "demo_reach_wave.h5";
    x.file = formats::readClipOutput(x.h5.string());
    x.robot = formats::loadRobot(x.file.attributes.at("robot_config"));
    return x;
  }();
  struct Remover {
    fs::path dir;
    ~Remover() { fs::remove_all(dir); }
  };
  static const Remover remover{d.dir};
  return d;
}

// The rows every check looks at: first, a quarter, a half, three quarters, last.
std::vector<int> someRows(int T) { return {0, T / 4, T / 2, 3 * T / 4, T - 1}; }

// A minimal .npz reader for the tests (stored entries, '<f8' and '<U' arrays): name → shape, values.
struct NpyArray {
  std::vector<size_t> shape;
  std::vector<double> f8;
  std::vector<std::string> strings;
};
std::map<std::string, NpyArray> readNpz(const fs::path& path) {
  const std::string z = fileText(path);
  auto u16 = [&](size_t at) {
    return static_cast<uint32_t>(static_cast<unsigned char>(z[at])) |
           static_cast<uint32_t>(static_cast<unsigned char>(z[at + 1])) << 8;
  };
  auto u32 = [&](size_t at) { return u16(at) | u16(at + 2) << 16; };
  std::map<std::string, NpyArray> out;
  for (size_t at = 0; at + 30 <= z.size() && u32(at) == 0x04034b50;) {
    const uint32_t size = u32(at + 18), name_len = u16(at + 26), extra = u16(at + 28);
    std::string name = z.substr(at + 30, name_len);
    const std::string npy = z.substr(at + 30 + name_len + extra, size);
    at += 30 + name_len + extra + size;
    const size_t header_len =
        static_cast<unsigned char>(npy[8]) | static_cast<size_t>(static_cast<unsigned char>(npy[9])) << 8;
    const std::string header = npy.substr(10, header_len);
    NpyArray a;
    const size_t s0 = header.find("'shape': (") + 10, s1 = header.find(')', s0);
    std::stringstream shape(header.substr(s0, s1 - s0));
    for (std::string d; std::getline(shape, d, ',');)
      if (d.find_first_not_of(' ') != std::string::npos) a.shape.push_back(std::stoul(d));
    size_t n = 1;
    for (size_t d : a.shape) n *= d;
    const char* data = npy.data() + 10 + header_len;
    if (header.find("'<f8'") != std::string::npos) {
      a.f8.resize(n);
      std::memcpy(a.f8.data(), data, 8 * n);
    } else {
      const size_t u = header.find("'<U") + 3, width = std::stoul(header.substr(u));
      for (size_t k = 0; k < n; ++k) {
        std::string s;
        for (size_t c = 0; c < width; ++c) {
          uint32_t cp;
          std::memcpy(&cp, data + 4 * (k * width + c), 4);
          if (cp) s += static_cast<char>(cp);  // the tests' names are ASCII
        }
        a.strings.push_back(s);
      }
    }
    out[name.substr(0, name.size() - 4)] = a;
  }
  return out;
}

}  // namespace

TEST(Export, NpyHeaderIsPaddedTo64Bytes) {
  const double x[6] = {1, 2, 3, 4, 5, 6};
  for (const std::vector<size_t>& shape : {std::vector<size_t>{}, {6}, {2, 3}, {1, 2, 3}}) {
    const std::string npy = formats::npyDoubles(shape, x);
    ASSERT_EQ(npy.compare(0, 6, "\x93NUMPY"), 0);
    const size_t header_len =
        static_cast<unsigned char>(npy[8]) | static_cast<size_t>(static_cast<unsigned char>(npy[9])) << 8;
    EXPECT_EQ((10 + header_len) % 64, 0u);
    EXPECT_EQ(npy[10 + header_len - 1], '\n');
  }
  EXPECT_NE(formats::npyDoubles({2, 3}, x).find("'shape': (2, 3)"), std::string::npos);
  EXPECT_NE(formats::npyDoubles({6}, x).find("'shape': (6,)"), std::string::npos);
  EXPECT_NE(formats::npyDoubles({}, x).find("'shape': ()"), std::string::npos);
  EXPECT_NE(formats::npyStrings({"a", "abc"}).find("'descr': '<U3'"), std::string::npos);
}

TEST(Export, YamlNumbersAreYaml11Floats) {
  EXPECT_EQ(formats::yamlNumber(1e-05), "1.0e-05");
  EXPECT_EQ(formats::yamlNumber(2), "2.0");
  EXPECT_EQ(formats::yamlNumber(-0.25), "-0.25");
  EXPECT_EQ(formats::yamlNumber(1e22), "1.0e+22");
  EXPECT_EQ(formats::yamlNumber(0.1 + 0.2), "0.30000000000000004");
}

// A given MJCF's joints in document order (comments skipped, bodies tracked), and the refusals.
TEST(Export, MjcfJointsInDocumentOrder) {
  const std::string xml =
      "<mujoco><default><joint name='not_a_joint'/></default><worldbody>\n"
      "<!-- <joint name='commented'/> -->\n"
      "<body name='base'><freejoint name='root'/><body name=\"a\"><joint name=\"j&amp;1\" axis='0 0 1'/></body>\n"
      "<body name='b'><joint type='slide' name='j2'/><body name='c'/></body></body></worldbody></mujoco>";
  const auto joints = formats::mjcfJoints(xml, "t.xml");
  ASSERT_EQ(joints.size(), 3u);
  EXPECT_EQ(joints[0].type, "free");
  EXPECT_EQ(joints[0].body, "base");
  EXPECT_EQ(joints[1].name, "j&1");
  EXPECT_EQ(joints[1].type, "hinge");
  EXPECT_EQ(joints[1].body, "a");
  EXPECT_EQ(joints[2].type, "slide");
  EXPECT_EQ(joints[2].body, "b");
  auto refused = [](const std::string& text, const std::string& what) {
    try {
      formats::mjcfJoints(text, "t.xml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find("t.xml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused("<mujoco><worldbody><body name='b'><joint name='x' type='ball'/></body></worldbody></mujoco>", "ball");
  refused("<mujoco><worldbody><include file='robot.xml'/></worldbody></mujoco>", "include");
  refused("<mujoco></mujoco>", "no <worldbody>");
  refused("<mujoco><worldbody><body name='b'><joint name='x'", "not closed");
  // Mapped onto the demo's robot: the first joint must be a free joint on its base link.
  const Model& model = demo().robot.model;
  EXPECT_THROW(formats::mjcfJointMap(joints, model, "t.xml"), ModelError);
  std::vector<formats::MjcfJoint> ours{{"root", "free", model.body_name[0]}};
  for (int j = model.nj - 1; j >= 0; --j) ours.push_back({model.joint_name[model.bodyOfJoint(j)], "hinge", "x"});
  const std::vector<int> col = formats::mjcfJointMap(ours, model, "t.xml");
  ASSERT_EQ(static_cast<int>(col.size()), model.nj);
  EXPECT_EQ(col.front(), model.nj - 1);  // reversed order, mapped by name
  ours.pop_back();
  try {
    formats::mjcfJointMap(ours, model, "t.xml");
    ADD_FAILURE() << "a joint missing was accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("has no joint for"), std::string::npos) << e.what();
  }
}

// --fps: a row at a recorded sample is that sample exactly; between them the joints are interpolated
// linearly and the base quaternion stays a unit quaternion between its neighbours.
TEST(Export, ResamplingIsExactAtTheRecordedSamples) {
  const Demo& d = demo();
  const ClipResult& r = d.file.result;
  const FeasibilityReport rep;
  const int T = r.steps();
  ASSERT_EQ(r.rate, 200);
  const formats::ExportMotion same = formats::exportMotion(r, rep);
  EXPECT_EQ(same.frames(), T);
  EXPECT_EQ(same.q.data, r.q.data);
  EXPECT_EQ(same.v.data, r.v.data);
  for (double fps : {100.0, 30.0, 400.0, 1000.0, 7.0}) {
    SCOPED_TRACE(fps);
    const formats::ExportMotion m = formats::exportMotion(r, rep, fps);
    EXPECT_EQ(m.fps, fps);
    EXPECT_EQ(m.frames(), static_cast<int>(std::floor((T - 1) * fps / 200 + 1e-9)) + 1);
    int exact = 0;
    for (int k = 0; k < m.frames(); ++k) {
      EXPECT_NEAR(m.time(k, 0), r.time(0, 0) + k / fps, 1e-9);
      const double u = k * 200.0 / fps;
      if (u == std::floor(u)) {  // a recorded sample
        const int i = static_cast<int>(u);
        ++exact;
        for (const auto& [got, want] : {std::pair{&m.q, &r.q}, {&m.v, &r.v}, {&m.a, &r.a}, {&m.tau, &r.tau}})
          ASSERT_TRUE(got->operator[](k) == want->operator[](i)) << "row " << k << " vs sample " << i;
        continue;
      }
      const int i = static_cast<int>(std::floor(u));
      const double f = u - i;
      const auto q = m.q[k];
      EXPECT_NEAR(q.segment<4>(3).norm(), 1.0, 1e-12);
      EXPECT_LT((q.tail(q.size() - 7) - ((1 - f) * r.q[i] + f * r.q[i + 1]).tail(q.size() - 7)).norm(), 1e-12);
      EXPECT_LT((m.v[k].tail(q.size() - 7) - ((1 - f) * r.v[i] + f * r.v[i + 1]).tail(q.size() - 7)).norm(), 1e-9);
      const Eigen::Quaterniond Q(q(3), q(4), q(5), q(6)), Q0(r.q(i, 3), r.q(i, 4), r.q(i, 5), r.q(i, 6)),
          Q1(r.q(i + 1, 3), r.q(i + 1, 4), r.q(i + 1, 5), r.q(i + 1, 6));
      EXPECT_LE(Q.angularDistance(Q0), Q0.angularDistance(Q1) + 1e-12);
      EXPECT_LE(Q.angularDistance(Q1), Q0.angularDistance(Q1) + 1e-12);
    }
    EXPECT_GT(exact, 0);
  }
  for (double bad : {0.0 - 1, 1e9, std::nan("")})
    EXPECT_THROW(formats::exportMotion(r, rep, bad), std::invalid_argument);
}

// --clip-only: the rows from clip_start to usable_until, as recorded; refused when none is usable.
TEST(Export, ClipOnlyKeepsTheClipsRows) {
  const Demo& d = demo();
  const ClipResult& r = d.file.result;
  const json report = json::parse(fileText(d.dir / "demo_reach_wave.report.json"));
  FeasibilityReport rep;
  rep.clip_start = report["trajectory"]["clip_start_s"];
  rep.usable_until = report["usable_until_s"];
  ASSERT_GT(rep.clip_start, 0);
  ASSERT_LT(rep.usable_until, r.time(r.steps() - 1, 0));
  formats::ExportMotion m = formats::exportMotion(r, rep);
  formats::cutToClip(m);
  EXPECT_TRUE(m.clip_only);
  const int first = static_cast<int>(std::ceil(rep.clip_start * r.rate - 1e-6));
  ASSERT_GT(m.frames(), 0);
  EXPECT_EQ(m.time(0, 0), r.time(first, 0));
  EXPECT_LE(m.time(m.frames() - 1, 0), rep.usable_until + 1e-6);
  EXPECT_GT(m.time(m.frames() - 1, 0), rep.usable_until - 1 / r.rate);
  for (int k : someRows(m.frames())) EXPECT_TRUE(m.q[k] == r.q[first + k]) << k;
  // Through the binary: the npz's first row is the clip's first frame.
  std::string log;
  const fs::path out = d.dir / "clip_only.npz";
  ASSERT_EQ(runMrac("export " + d.h5.string() + " --format npz --clip-only -o " + out.string(), &log), 0) << log;
  const auto z = readNpz(out);
  EXPECT_EQ(z.at("time").f8.front(), r.time(first, 0));
  EXPECT_EQ(z.at("dof_pos").shape[0], static_cast<size_t>(m.frames()));
  // An output usable nowhere.
  rep.usable_until = 0;
  formats::ExportMotion none = formats::exportMotion(r, rep);
  EXPECT_THROW(formats::cutToClip(none), std::invalid_argument);
}

// links/ of the HDF5 read back: the model's URDF links in order, each step's world pose from our forward
// kinematics of the recorded q (MuJoCo checks them on H1 and G1 below); a file without it is refused.
TEST(Export, LinkPosesInTheHdf5ReadBack) {
  const Demo& d = demo();
  EXPECT_FALSE(d.file.has_link_poses);  // opt-in (--link-poses): +74 % on this file
  const fs::path dir = d.dir / "link_poses", h5 = dir / "demo_reach_wave.h5";
  std::string log;
  ASSERT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --link-poses --progress no -o " + dir.string(), &log), 0)
      << log;
  const formats::ClipFile file = formats::readClipOutput(h5.string());
  EXPECT_TRUE(file.has_link_poses);
  EXPECT_EQ(json::parse(file.attributes.at("parameters"))["link_poses"], true);
  const formats::LinkPoses links = formats::readLinkPoses(h5.string());
  const Model& model = d.robot.model;
  const ClipResult& r = file.result;
  EXPECT_EQ(r.q.data, d.file.result.q.data);  // the same output, with the poses beside it
  const size_t B = model.frames.size() - d.robot.config.extra_frames.size();
  ASSERT_EQ(links.names.size(), B);
  for (size_t b = 0; b < B; ++b) EXPECT_EQ(links.names[b], model.frames[b].name);
  ASSERT_EQ(links.position.rows(), r.steps());
  ASSERT_EQ(links.orientation.cols, static_cast<int>(4 * B));
  Data data(model);
  double worst = 0;
  for (int k : someRows(r.steps())) {
    forwardKinematics(model, data, r.q[k]);
    for (size_t b = 0; b < B; ++b) {
      const Pose X = framePlacement(model, data, static_cast<int>(b));
      const double* q = &links.orientation.data[static_cast<size_t>(k) * 4 * B + 4 * b];
      EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-14);
      worst = std::max(worst, (quatToRot(q[0], q[1], q[2], q[3]) - X.R).norm());
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(links.position(k, static_cast<int>(3 * b) + c) - X.p(c)));
    }
  }
  EXPECT_LT(worst, 1e-14);
  // The base link's position is q's base position (the root of the FK).
  const int base = model.frameId(model.body_name[0]);
  ASSERT_GE(base, 0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(links.position(0, 3 * base + c), r.q(0, c), 1e-15);
  // An output without links/ (written before it): refused naming the file and the group.
  const fs::path old = d.h5;
  try {
    formats::readLinkPoses(old.string());
    ADD_FAILURE() << "a file without links/ was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(old.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'links'"), std::string::npos) << e.what();
  }
}

// The npz read by numpy: every GMR key, its dtype and shape, and the values against the HDF5 and our
// forward kinematics (exactly: float64 written and read back bit for bit).
TEST(Export, NpzReadByNumpy) {
  const std::string py = pythonWith("numpy");
  if (py.empty()) GTEST_SKIP() << "python3 with numpy not found (Debian: apt-get install python3-numpy)";
  const Demo& d = demo();
  const fs::path out = d.dir / "numpy_check.npz", dump = d.dir / "numpy_check.json";
  std::string log;
  ASSERT_EQ(runMrac("export " + d.h5.string() + " --format npz -o " + out.string(), &log), 0) << log;
  const std::string script =
      "import json, sys, numpy\n"
      "d = numpy.load(sys.argv[1])\n"
      "rows = [int(r) for r in sys.argv[3].split(',')]\n"
      "o = {'files': sorted(d.files), 'dtype': {k: d[k].dtype.str for k in d.files},\n"
      "     'shape': {k: list(d[k].shape) for k in d.files}, 'fps': float(d['fps']),\n"
      "     'clip_start': float(d['clip_start']), 'usable_until': float(d['usable_until']),\n"
      "     'dof_names': [str(s) for s in d['dof_names']], 'link_body_list': [str(s) for s in d['link_body_list']],\n"
      "     'meta': json.loads(str(d['meta'][0]))}\n"
      "for k in ['root_pos', 'root_rot', 'dof_pos', 'joint_vel', 'root_lin_vel', 'root_ang_vel', 'local_body_pos', "
      "'local_body_rot', 'time']:\n"
      "    o[k] = [d[k][r].tolist() for r in rows]\n"
      "json.dump(o, open(sys.argv[2], 'w'))\n";
  const fs::path script_path = d.dir / "numpy_check.py";
  std::ofstream(script_path) << script;
  const ClipResult& r = d.file.result;
  const std::vector<int> rows = someRows(r.steps());
  std::string row_list;
  for (int k : rows) row_list += (row_list.empty() ? "" : ",") + std::to_string(k);
  ASSERT_EQ(shell(py + " " + script_path.string() + " " + out.string() + " " + dump.string() + " " + row_list, &log), 0)
      << log;
  const json o = json::parse(fileText(dump));
  const Model& model = d.robot.model;
  const size_t nj = static_cast<size_t>(model.nj), T = static_cast<size_t>(r.steps());
  const size_t B = model.frames.size() - d.robot.config.extra_frames.size();
  for (const char* k : {"fps", "root_pos", "root_rot", "dof_pos", "dof_names", "local_body_pos", "link_body_list",
                        "joint_vel", "root_lin_vel", "root_ang_vel", "usable_until", "clip_start"})
    EXPECT_NE(std::find(o["files"].begin(), o["files"].end(), k), o["files"].end()) << k;
  EXPECT_EQ(o["dtype"]["root_pos"], "<f8");
  EXPECT_EQ(o["shape"]["root_pos"], json({T, 3}));
  EXPECT_EQ(o["shape"]["root_rot"], json({T, 4}));
  EXPECT_EQ(o["shape"]["dof_pos"], json({T, nj}));
  EXPECT_EQ(o["shape"]["local_body_pos"], json({T, B, 3}));
  EXPECT_EQ(o["shape"]["link_body_list"], json({B}));
  EXPECT_EQ(o["fps"], 200.0);
  EXPECT_EQ(o["dof_names"].get<std::vector<std::string>>(), r.joint_names);
  EXPECT_EQ(o["meta"]["robot"], model.name);
  const json report = json::parse(fileText(d.dir / "demo_reach_wave.report.json"));
  EXPECT_EQ(o["clip_start"], report["trajectory"]["clip_start_s"]);
  EXPECT_EQ(o["usable_until"], report["usable_until_s"]);
  EXPECT_GT(o["clip_start"].get<double>(), 0);  // the lead-in is kept
  Data data(model);
  for (size_t n = 0; n < rows.size(); ++n) {
    const int k = rows[n];
    SCOPED_TRACE(k);
    const auto q = r.q[k];
    const auto v = r.v[k];
    EXPECT_EQ(o["time"][n], r.time(k, 0));
    EXPECT_EQ(o["root_pos"][n], json({q(0), q(1), q(2)}));
    EXPECT_EQ(o["root_rot"][n], json({q(4), q(5), q(6), q(3)}));  // x y z w
    for (size_t j = 0; j < nj; ++j) {
      EXPECT_EQ(o["dof_pos"][n][j], q(7 + j));
      EXPECT_EQ(o["joint_vel"][n][j], v(6 + j));
    }
    forwardKinematics(model, data, q);
    const Pose X_WB = basePose(q);
    const Vec3 w = X_WB.R * v.head<3>(), lin = X_WB.R * v.segment<3>(3);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(o["root_ang_vel"][n][c].get<double>(), w(c), 1e-12);
      EXPECT_NEAR(o["root_lin_vel"][n][c].get<double>(), lin(c), 1e-12);
    }
    for (size_t b = 0; b < B; ++b) {
      EXPECT_EQ(o["link_body_list"][b], model.frames[b].name);
      const Pose X_WF = framePlacement(model, data, static_cast<int>(b));
      // The body in the world again from its root-frame pose.
      const Vec3 p(o["local_body_pos"][n][b][0], o["local_body_pos"][n][b][1], o["local_body_pos"][n][b][2]);
      const auto& qb = o["local_body_rot"][n][b];
      const Mat3 R = quatToRot(qb[3], qb[0], qb[1], qb[2]);
      EXPECT_LT((X_WB.act(p) - X_WF.p).norm(), 1e-12) << model.frames[b].name;
      EXPECT_LT((X_WB.R * R - X_WF.R).norm(), 1e-12) << model.frames[b].name;
    }
  }
  // --fps 30: every third row is a recorded sample (row 3 is sample 20).
  ASSERT_EQ(runMrac("export " + d.h5.string() + " --format npz --fps 30 -o " + out.string(), &log), 0) << log;
  ASSERT_EQ(shell(py + " " + script_path.string() + " " + out.string() + " " + dump.string() + " 0,1,3", &log), 0)
      << log;
  const json o30 = json::parse(fileText(dump));
  EXPECT_EQ(o30["fps"], 30.0);
  EXPECT_EQ(o30["shape"]["dof_pos"][0], (T - 1) * 30 / 200 + 1);
  EXPECT_EQ(o30["dof_pos"][2][0], r.q(20, 7));
  EXPECT_EQ(o30["time"][2], r.time(20, 0));
}

// The ROS 2 YAML read by PyYAML (the parser `ros2 topic pub` uses): the JointTrajectory's fields and
// the base path against the HDF5, exactly. At --fps 50 (every fourth recorded row: pure-Python PyYAML
// takes 6 s for the 8 MB of the full rate).
TEST(Export, Ros2YamlReadByPyYaml) {
  const std::string py = pythonWith("yaml");
  if (py.empty()) GTEST_SKIP() << "python3 with yaml not found (Debian: apt-get install python3-yaml)";
  const Demo& d = demo();
  const fs::path out = d.dir / "ros2_check.yaml", base = d.dir / "ros2_check.base_path.yaml",
                 dump = d.dir / "ros2_check.json";
  std::string log;
  ASSERT_EQ(runMrac("export " + d.h5.string() + " --format ros2 --fps 50 -o " + out.string(), &log), 0) << log;
  ASSERT_TRUE(fs::exists(base)) << log;
  const std::string script =
      "import json, sys, yaml\n"
      "load = lambda p: yaml.load(open(p), Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))\n"
      "t = load(sys.argv[1])\n"
      "b = load(sys.argv[2])\n"
      "rows = [int(r) for r in sys.argv[4].split(',')]\n"
      "o = {'joint_names': t['joint_names'], 'points': len(t['points']), 'poses': len(b['poses']),\n"
      "     'frame_id': b['header']['frame_id'], 'p': [t['points'][r] for r in rows],\n"
      "     'pose': [b['poses'][r]['pose'] for r in rows]}\n"
      "json.dump(o, open(sys.argv[3], 'w'))\n";
  const fs::path script_path = d.dir / "ros2_check.py";
  std::ofstream(script_path) << script;
  const ClipResult& r = d.file.result;
  const int T = (r.steps() - 1) / 4 + 1;
  const std::vector<int> rows = someRows(T);
  std::string row_list;
  for (int k : rows) row_list += (row_list.empty() ? "" : ",") + std::to_string(k);
  ASSERT_EQ(shell(py + " " + script_path.string() + " " + out.string() + " " + base.string() + " " + dump.string() +
                      " " + row_list,
                  &log),
            0)
      << log;
  const json o = json::parse(fileText(dump));
  EXPECT_EQ(o["joint_names"].get<std::vector<std::string>>(), r.joint_names);
  EXPECT_EQ(o["points"], T);
  EXPECT_EQ(o["poses"], T);
  EXPECT_EQ(o["frame_id"], "world");
  const size_t nj = r.joint_names.size();
  for (size_t n = 0; n < rows.size(); ++n) {
    const int k = 4 * rows[n];  // the recorded sample
    SCOPED_TRACE(k);
    const json& p = o["p"][n];
    for (size_t j = 0; j < nj; ++j) {
      ASSERT_TRUE(p["positions"][j].is_number_float());
      EXPECT_EQ(p["positions"][j], r.q(k, 7 + j));
      EXPECT_EQ(p["velocities"][j], r.v(k, 6 + j));
      EXPECT_EQ(p["accelerations"][j], r.a(k, 6 + j));
      EXPECT_EQ(p["effort"][j], r.tau(k, 6 + j));
    }
    const long long ns = std::llround((r.time(k, 0) - r.time(0, 0)) * 1e9);
    EXPECT_EQ(p["time_from_start"]["sec"], ns / 1000000000);
    EXPECT_EQ(p["time_from_start"]["nanosec"], ns % 1000000000);
    const json& pose = o["pose"][n];
    EXPECT_EQ(pose["position"]["x"], r.q(k, 0));
    EXPECT_EQ(pose["position"]["y"], r.q(k, 1));
    EXPECT_EQ(pose["position"]["z"], r.q(k, 2));
    EXPECT_EQ(pose["orientation"]["w"], r.q(k, 3));
    EXPECT_EQ(pose["orientation"]["x"], r.q(k, 4));
    EXPECT_EQ(pose["orientation"]["y"], r.q(k, 5));
    EXPECT_EQ(pose["orientation"]["z"], r.q(k, 6));
  }
}

#if MRAC_TEST_WITH_MUJOCO
// The mujoco export in MuJoCo: the written MJCF loaded, qpos and qvel set from the export, and its body
// positions and velocities (mj_objectVelocity of each body frame, world-aligned) against our forward
// kinematics of the same recorded q, v; the soles on MuJoCo's floor at the first and last rows.
TEST(Export, MujocoExportMatchesOwnKinematics) {
  const Demo& d = demo();
  const fs::path out = d.dir / "mujoco_check.npz", xml = d.dir / "mujoco_check.xml";
  std::string log;
  ASSERT_EQ(runMrac("export " + d.h5.string() + " --format mujoco -o " + out.string(), &log), 0) << log;
  ASSERT_TRUE(fs::exists(xml)) << log;
  const auto z = readNpz(out);
  const test::MjModelPtr m = test::loadMjcf(fileText(xml));
  const test::MjDataPtr md(mj_makeData(m.get()));
  const Model& model = d.robot.model;
  const ClipResult& r = d.file.result;
  const size_t T = static_cast<size_t>(r.steps());
  ASSERT_EQ(z.at("qpos").shape, (std::vector<size_t>{T, static_cast<size_t>(m->nq)}));
  ASSERT_EQ(z.at("qvel").shape, (std::vector<size_t>{T, static_cast<size_t>(m->nv)}));
  // joint_names: MuJoCo's joints after the free joint, in qpos order.
  const auto& names = z.at("joint_names").strings;
  ASSERT_EQ(names.size(), static_cast<size_t>(model.nj));
  for (size_t k = 0; k < names.size(); ++k) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, names[k].c_str());
    ASSERT_GE(id, 0) << names[k];
    EXPECT_EQ(m->jnt_qposadr[id], static_cast<int>(7 + k)) << names[k];
  }
  Data data(model);
  double worst_p = 0, worst_v = 0;
  for (int k : someRows(r.steps())) {
    for (int i = 0; i < m->nq; ++i) md->qpos[i] = z.at("qpos").f8[k * m->nq + i];
    for (int i = 0; i < m->nv; ++i) md->qvel[i] = z.at("qvel").f8[k * m->nv + i];
    mj_forward(m.get(), md.get());
    forwardKinematics(model, data, r.q[k], r.v[k]);
    for (size_t f = 0; f < model.frames.size(); ++f) {
      const int body = mj_name2id(m.get(), mjOBJ_BODY, model.frames[f].name.c_str());
      if (body < 0) continue;  // an extra frame (a site)
      const Pose X = framePlacement(model, data, static_cast<int>(f));
      worst_p = std::max(worst_p, (test::mujocoBodyPose(md.get(), body).p - X.p).norm());
      // Ours: the body's velocity (body coordinates) at the frame's origin, world-aligned.
      const Frame& fr = model.frames[f];
      const Mat3 R_WB = data.oMi[fr.body].R;
      const Vec3 w = data.v[fr.body].head<3>(), vb = data.v[fr.body].tail<3>() + w.cross(fr.placement.p);
      mjtNum res[6];
      mj_objectVelocity(m.get(), md.get(), mjOBJ_XBODY, body, res, 0);
      worst_v = std::max(worst_v, (Vec3(res[0], res[1], res[2]) - R_WB * w).norm());
      worst_v = std::max(worst_v, (Vec3(res[3], res[4], res[5]) - R_WB * vb).norm());
    }
  }
  std::printf("MuJoCo vs ours over %zu rows: body positions %.3g m, velocities %.3g\n", someRows(r.steps()).size(),
              worst_p, worst_v);
  EXPECT_LT(worst_p, 1e-9) << "m";
  EXPECT_LT(worst_v, 1e-9) << "m/s, rad/s";
  // qacc: MuJoCo's M qacc + c (mj_rne) at the exported state is our inverse dynamics of the recorded
  // (q, v, a) without contact, mapped to qvel's coordinates (lin = R_WB τ_lin, ang = τ_ang).
  double worst_id = 0;
  std::vector<mjtNum> rne(static_cast<size_t>(m->nv));
  for (int k : someRows(r.steps())) {
    for (int i = 0; i < m->nq; ++i) md->qpos[i] = z.at("qpos").f8[k * m->nq + i];
    for (int i = 0; i < m->nv; ++i) md->qvel[i] = z.at("qvel").f8[k * m->nv + i];
    mj_forward(m.get(), md.get());
    for (int i = 0; i < m->nv; ++i) md->qacc[i] = z.at("qacc").f8[k * m->nv + i];
    mj_rne(m.get(), md.get(), 1, rne.data());
    VecX ours = rnea(model, data, r.q[k], r.v[k], r.a[k]);
    const Mat3 R = basePose(r.q[k]).R;
    VecX mapped(model.nv);
    mapped.head<3>() = R * ours.segment<3>(3);
    mapped.segment<3>(3) = ours.head<3>();
    for (size_t j = 0; j < names.size(); ++j) mapped(6 + j) = ours(model.jointV(model.jointIndex(names[j])));
    worst_id = std::max(worst_id, test::relErr(Eigen::Map<const VecX>(rne.data(), m->nv), mapped));
    // qfrc_actuator: the recorded torques in the same coordinates.
    const double* f = &z.at("qfrc_actuator").f8[static_cast<size_t>(k) * m->nv];
    EXPECT_LT((Eigen::Map<const Vec3>(f) - R * r.tau[k].segment<3>(3)).norm(), 1e-12);
    for (size_t j = 0; j < names.size(); ++j) EXPECT_EQ(f[6 + j], r.tau(k, model.jointV(model.jointIndex(names[j]))));
  }
  std::printf("MuJoCo's inverse dynamics of the exported qacc vs ours: %.3g relative\n", worst_id);
  EXPECT_LT(worst_id, 1e-9);
  // The soles' corner spheres touch MuJoCo's floor (within 2 mm) standing at the start and the end.
  for (int k : {0, r.steps() - 1}) {
    for (int i = 0; i < m->nq; ++i) md->qpos[i] = z.at("qpos").f8[k * m->nq + i];
    mj_forward(m.get(), md.get());
    for (const auto& foot : d.robot.config.feet)
      for (size_t c = 0; c < foot.sole_polygon.size(); ++c) {
        const int g =
            mj_name2id(m.get(), mjOBJ_GEOM, verify::soleCornerGeom(foot.sole_frame, static_cast<int>(c)).c_str());
        ASSERT_GE(g, 0);
        EXPECT_NEAR(md->geom_xpos[3 * g + 2] - m->geom_size[3 * g], 0.0, 2e-3) << foot.sole_frame << " corner " << c;
      }
  }
}

// Issue 14 "Proof": the mujoco export of the demo on the corpus H1 and G1 in MuJoCo, every frame:
// mj_kinematics from the exported qpos puts every body where our forward kinematics does, and the
// soles' corner spheres on the floor (within 2 mm: the feet stay planted in the demo).
TEST(Export, MujocoExportOfH1AndG1KeepsTheFeetOnTheFloor) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const char* name : {"h1", "g1"}) {
    SCOPED_TRACE(name);
    const fs::path dir = demo().dir / name;
    std::string log;
    ASSERT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --link-poses --robot " + std::string(name) + " -o " +
                          dir.string(),
                      &log),
              0)
        << log;
    const fs::path h5 = dir / "demo_reach_wave.h5", out = dir / "mj.npz", xml = dir / "mj.xml";
    ASSERT_EQ(runMrac("export " + h5.string() + " --format mujoco -o " + out.string(), &log), 0) << log;
    const formats::ClipFile file = formats::readClipOutput(h5.string());
    const Robot robot = formats::loadRobot(file.attributes.at("robot_config"));
    const auto z = readNpz(out);
    const test::MjModelPtr m = test::loadMjcf(fileText(xml));
    const test::MjDataPtr md(mj_makeData(m.get()));
    Data data(robot.model);
    const int T = file.result.steps();
    // The HDF5's links/ read back: every link is a body of the MJCF (fixed joints included).
    const formats::LinkPoses links = formats::readLinkPoses(h5.string());
    const int B = static_cast<int>(links.names.size());
    ASSERT_EQ(links.position.rows(), T);
    ASSERT_EQ(links.orientation.rows(), T);
    std::vector<int> link_body(B);
    for (int b = 0; b < B; ++b) {
      link_body[b] = mj_name2id(m.get(), mjOBJ_BODY, links.names[b].c_str());
      ASSERT_GE(link_body[b], 0) << links.names[b] << " is not a body of the MJCF";
    }
    EXPECT_EQ(B + 1, m->nbody);  // every body but MuJoCo's world
    double worst_p = 0, worst_sole = 0, worst_link_p = 0, worst_link_q = 0;
    for (int k = 0; k < T; ++k) {
      for (int i = 0; i < m->nq; ++i) md->qpos[i] = z.at("qpos").f8[static_cast<size_t>(k) * m->nq + i];
      mj_kinematics(m.get(), md.get());
      forwardKinematics(robot.model, data, file.result.q[k]);
      for (int b = 0; b < B; ++b) {  // MuJoCo's xpos, xquat (w x y z) on the same qpos
        const mjtNum* xp = md->xpos + 3 * link_body[b];
        const mjtNum* xq = md->xquat + 4 * link_body[b];
        const double* p = &links.position.data[static_cast<size_t>(k) * 3 * B + 3 * b];
        const double* q = &links.orientation.data[static_cast<size_t>(k) * 4 * B + 4 * b];
        EXPECT_GE(q[0], 0);
        worst_link_p = std::max(worst_link_p, Vec3(p[0] - xp[0], p[1] - xp[1], p[2] - xp[2]).norm());
        double dot = 0;
        for (int c = 0; c < 4; ++c) dot += q[c] * xq[c];
        worst_link_q = std::max(worst_link_q, 1 - std::abs(dot));  // the same rotation: q = ±xquat
      }
      for (size_t f = 0; f < robot.model.frames.size(); ++f) {
        const int body = mj_name2id(m.get(), mjOBJ_BODY, robot.model.frames[f].name.c_str());
        if (body >= 0)
          worst_p = std::max(worst_p, (test::mujocoBodyPose(md.get(), body).p -
                                       framePlacement(robot.model, data, static_cast<int>(f)).p)
                                          .norm());
      }
      for (const auto& foot : robot.config.feet)
        for (size_t c = 0; c < foot.sole_polygon.size(); ++c) {
          const int g =
              mj_name2id(m.get(), mjOBJ_GEOM, verify::soleCornerGeom(foot.sole_frame, static_cast<int>(c)).c_str());
          ASSERT_GE(g, 0);
          worst_sole = std::max(worst_sole, std::abs(md->geom_xpos[3 * g + 2] - m->geom_size[3 * g]));
        }
    }
    std::printf(
        "%s: %d frames in MuJoCo: body positions within %.3g m of ours, sole corners within %.3g m of the floor\n",
        name, T, worst_p, worst_sole);
    EXPECT_LT(worst_p, 1e-9);
    EXPECT_LT(worst_sole, 2e-3);
    std::printf("%s: links/ of the HDF5, %d links x %d steps, vs MuJoCo's xpos %.3g m, xquat 1-|<q, xquat>| %.3g\n",
                name, B, T, worst_link_p, worst_link_q);
    EXPECT_LT(worst_link_p, 1e-9);
    EXPECT_LT(worst_link_q, 1e-12);
  }
}

// A given MJCF (MuJoCo Menagerie's H1 and G1, its meshes left out since the corpus has none): the
// export's joint order is MuJoCo's qpos order for it, the names mapped (H1's lack URDF's "_joint"), and
// qpos put into it places the bodies as our kinematics does (Menagerie's H1 numbers are rounded: 1e-5 m;
// its G1 is 1 cm off at the waist, below).
// The actuators, sensors, keyframes, options and the joints' actuatorfrcrange are left out too (G1's
// use attributes and an integrator newer than MuJoCo 2.2.2).
TEST(Export, MujocoExportInAGivenMjcfsJointOrder) {
  MRAC_REQUIRE_CORPUS(corpus);
  // Menagerie's G1 is not the corpus URDF's G1 at the waist: waist_roll_link 0.044 m above waist_yaw_link
  // and torso_link at it, the URDF 0.035 m and 0.019 m above that: the torso and arms 1 cm apart.
  struct Given {
    const char* robot;
    const char* mjcf;
    double tolerance;  // m
  };
  for (auto [name, mjcf, tolerance] :
       {Given{"h1", "unitree_h1/h1_menagerie.xml", 1e-5}, Given{"g1", "unitree_g1/g1_menagerie.xml", 0.0101}}) {
    SCOPED_TRACE(name);
    const fs::path dir = demo().dir / (std::string(name) + "_given");
    const fs::path given = fs::path(corpus) / "robots" / mjcf;
    std::string log;
    ASSERT_EQ(
        runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --robot " + std::string(name) + " -o " + dir.string(), &log),
        0)
        << log;
    const fs::path h5 = dir / "demo_reach_wave.h5", out = dir / "given.npz";
    ASSERT_EQ(
        runMrac("export " + h5.string() + " --format mujoco --mjcf " + given.string() + " -o " + out.string(), &log), 0)
        << log;
    EXPECT_FALSE(fs::exists(dir / "given.xml"));  // the given MJCF is only read
    const auto z = readNpz(out);
    // The MJCF without its meshes.
    std::string text = fileText(given);
    text = std::regex_replace(text, std::regex("<mesh [^>]*/>"), "");
    text = std::regex_replace(text, std::regex("<geom [^>]*mesh=\"[^\"]*\"[^>]*/>"), "");
    text = std::regex_replace(text, std::regex("<geom class=\"visual\"[^>]*/>"), "");
    // Actuators (G1's use dampratio and inheritrange, newer than MuJoCo 2.2.2): not needed here.
    text = std::regex_replace(text, std::regex("<actuator>[\\s\\S]*?</actuator>"), "");
    text = std::regex_replace(text, std::regex("<position [^>]*/>"), "");
    text = std::regex_replace(text, std::regex(" actuatorfrcrange=\"[^\"]*\""), "");
    for (const char* block : {"sensor", "keyframe"})
      text = std::regex_replace(text, std::regex("<" + std::string(block) + ">[\\s\\S]*?</" + block + ">"), "");
    text = std::regex_replace(text, std::regex("<option [^>]*/>"), "");
    text = std::regex_replace(text, std::regex(" range=\"[^\"]*\""), "");  // G1: ranges without autolimits
    const test::MjModelPtr m = test::loadMjcf(text);
    const test::MjDataPtr md(mj_makeData(m.get()));
    const auto& names = z.at("joint_names").strings;
    ASSERT_EQ(static_cast<int>(names.size()) + 7, m->nq);
    for (size_t k = 0; k < names.size(); ++k) {
      const int id = mj_name2id(m.get(), mjOBJ_JOINT, names[k].c_str());
      ASSERT_GE(id, 0) << names[k];
      EXPECT_EQ(m->jnt_qposadr[id], static_cast<int>(7 + k)) << names[k];
    }
    const formats::ClipFile file = formats::readClipOutput(h5.string());
    const Robot robot = formats::loadRobot(file.attributes.at("robot_config"));
    EXPECT_EQ(z.at("model_joint_names").strings.size(), names.size());
    Data data(robot.model);
    double worst = 0;
    int compared = 0;
    for (int k : someRows(file.result.steps())) {
      for (int i = 0; i < m->nq; ++i) md->qpos[i] = z.at("qpos").f8[static_cast<size_t>(k) * m->nq + i];
      mj_kinematics(m.get(), md.get());
      forwardKinematics(robot.model, data, file.result.q[k]);
      for (int b = 1; b < m->nbody; ++b) {
        const int f = robot.model.frameId(mj_id2name(m.get(), mjOBJ_BODY, b));
        if (f < 0) continue;
        ++compared;
        worst = std::max(worst, (test::mujocoBodyPose(md.get(), b).p - framePlacement(robot.model, data, f).p).norm());
      }
    }
    std::printf("%s in %s: %d body positions within %.3g m of ours\n", name, mjcf, compared, worst);
    EXPECT_GT(compared, 10 * 5);
    EXPECT_LT(worst, tolerance);
  }
}
#endif

// Bad inputs: refused with the file named and the usage or input exit code; nothing written.
TEST(Export, BadInputsAreRefusedNamingTheFile) {
  const Demo& d = demo();
  const fs::path dir = d.dir / "bad";
  fs::create_directories(dir);
  std::string log;
  // Not an HDF5 file.
  const fs::path text = dir / "not_h5.h5";
  std::ofstream(text) << "this is not an HDF5 file\n";
  EXPECT_EQ(runMrac("export " + text.string() + " --format npz", &log), 3) << log;
  EXPECT_NE(log.find(text.string()), std::string::npos) << log;
  // An output without q.
  const fs::path no_q = dir / "no_q.h5";
  fs::copy_file(d.h5, no_q, fs::copy_options::overwrite_existing);
  {
    const hid_t f = h5test::openForWriting(no_q.string());
    ASSERT_GE(f, 0);
    ASSERT_TRUE(h5test::deleteLink(f, "q"));
    H5Fclose(f);
  }
  EXPECT_EQ(runMrac("export " + no_q.string() + " --format mujoco", &log), 3) << log;
  EXPECT_NE(log.find(no_q.string()), std::string::npos) << log;
  EXPECT_NE(log.find("q"), std::string::npos) << log;
  // Rates and formats.
  for (const char* fps : {"0", "-5", "1e9", "nan", "abc", "0.5", "1001"}) {
    EXPECT_EQ(
        runMrac("export " + d.h5.string() + " --format npz --fps " + fps + " -o " + (dir / "x.npz").string(), &log), 2)
        << fps << ": " << log;
    EXPECT_NE(log.find("--fps"), std::string::npos) << log;
  }
  EXPECT_EQ(runMrac("export " + d.h5.string() + " --format csv", &log), 2) << log;
  const fs::path copy = dir / "copy.h5";
  fs::copy_file(d.h5, copy, fs::copy_options::overwrite_existing);
  EXPECT_EQ(runMrac("export " + copy.string() + " --format npz -o " + copy.string(), &log), 2) << log;
  EXPECT_NE(log.find("is the input file"), std::string::npos) << log;
  EXPECT_EQ(fileText(copy), fileText(d.h5));  // untouched
  fs::remove(copy);
  EXPECT_EQ(runMrac("export " + d.h5.string() + " --format npz --mjcf " + text.string(), &log), 2) << log;
  // A given MJCF that is not the robot's.
  const fs::path other = dir / "other.xml";
  std::ofstream(other) << "<mujoco><worldbody><body name='x'><freejoint/></body></worldbody></mujoco>";
  EXPECT_EQ(runMrac("export " + d.h5.string() + " --format mujoco --mjcf " + other.string() + " -o " +
                        (dir / "m.npz").string(),
                    &log),
            3)
      << log;
  EXPECT_NE(log.find(other.string()), std::string::npos) << log;
  EXPECT_EQ(runMrac("export " + d.h5.string(), &log), 2) << log;  // --format is required
  EXPECT_EQ(runMrac("export " + (dir / "absent.h5").string() + " --format npz", &log), 2) << log;
  // An output that cannot be written: a folder in the way. Nothing left behind.
  fs::create_directories(dir / "in_the_way.npz");
  EXPECT_EQ(runMrac("export " + d.h5.string() + " --format npz -o " + (dir / "in_the_way.npz").string(), &log), 4)
      << log;
  EXPECT_NE(log.find("in_the_way.npz"), std::string::npos) << log;
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
    if (e.is_regular_file()) EXPECT_NE(e.path().extension(), ".npz") << e.path() << " written by a refused export";
  }
  fs::remove(dir / "in_the_way.npz");
}

// `run --export` (repeatable) with --output-fps and --clip-only: the files `mrac export` writes from the
// .h5 with the same options, byte for byte, beside the .h5; recorded in the parameters. `batch --export`:
// a clip whose export is missing (deleted, or asked for now) is made again, then up to date.
TEST(Export, RunAndBatchWriteTheExportsBesideTheOutput) {
  const Demo& d = demo();
  const fs::path dir = d.dir / "run_export", again = d.dir / "run_export_again";
  fs::create_directories(again);
  std::string log, run_log;
  ASSERT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --export npz --export mujoco --export ros2 "
                    "--output-fps 50 --clip-only --progress no -o " +
                        dir.string(),
                    &run_log),
            0)
      << run_log;
  const fs::path h5 = dir / "demo_reach_wave.h5";
  for (const char* f : {"npz", "mujoco", "ros2"}) {
    SCOPED_TRACE(f);
    const std::string out = formats::exportPathBeside((again / "demo_reach_wave.h5").string(), f);
    ASSERT_EQ(runMrac("export " + h5.string() + " --format " + f + " --fps 50 --clip-only -o " + out, &log), 0) << log;
    const std::vector<std::string> mine = formats::exportFiles(out, f);
    const std::vector<std::string> run = formats::exportFiles(formats::exportPathBeside(h5.string(), f), f);
    ASSERT_EQ(mine.size(), run.size());
    for (size_t k = 0; k < run.size(); ++k) {
      ASSERT_TRUE(fs::is_regular_file(run[k])) << run[k] << " not written by run --export\n" << run_log;
      EXPECT_NE(run_log.find(run[k]), std::string::npos) << run[k] << " not named in: " << run_log;
      EXPECT_TRUE(fileText(run[k]) == fileText(mine[k])) << run[k] << " differs from " << mine[k];
    }
  }
  const auto z = readNpz(dir / "demo_reach_wave.npz");
  EXPECT_EQ(z.at("fps").f8.at(0), 50.0);
  EXPECT_GT(z.at("time").f8.at(0), 0.0);  // --clip-only: from clip_start
  const formats::ClipFile file = formats::readClipOutput(h5.string());
  const json params = json::parse(file.attributes.at("parameters"));
  EXPECT_EQ(params["export"], json({"npz", "mujoco", "ros2"}));
  EXPECT_EQ(params["output_fps"], 50.0);
  EXPECT_EQ(params["clip_only"], true);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  // Refused: an unknown format, --output-fps out of range.
  EXPECT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --export csv -o " + dir.string(), &log), 2) << log;
  EXPECT_NE(log.find("--export"), std::string::npos) << log;
  EXPECT_EQ(runMrac("run " MRAC_DATA_DIR "/demo_reach_wave.bvh --output-fps 0 -o " + dir.string(), &log), 2) << log;
  EXPECT_NE(log.find("--output-fps"), std::string::npos) << log;

  // batch: a library of one short clip (the demo's first 120 frames).
  const fs::path lib = d.dir / "batch_lib", out = d.dir / "batch_out";
  fs::create_directories(lib);
  {
    std::ifstream in(MRAC_DATA_DIR "/demo_reach_wave.bvh");
    std::ofstream o(lib / "short.bvh");
    int k = -1;
    for (std::string line; std::getline(in, line);) {
      const bool header = line.rfind("Frames:", 0) == 0 || line.rfind("Frame Time", 0) == 0;
      if (line.rfind("Frames:", 0) == 0) line = "Frames: 120";
      if (k >= 0 && !header && k++ >= 120) break;
      if (line.rfind("MOTION", 0) == 0) k = 0;
      o << line << "\n";
    }
  }
  const std::string batch = "batch " + lib.string() + " -o " + out.string() + " --export ros2 --output-fps 25";
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  const fs::path yaml = out / "short.ros2.yaml", base = out / "short.ros2.base_path.yaml";
  ASSERT_TRUE(fs::is_regular_file(yaml)) << log;
  ASSERT_TRUE(fs::is_regular_file(base)) << log;
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  EXPECT_NE(log.find("1 up to date"), std::string::npos) << log;
  fs::remove(base);  // one file of the export missing: the clip is not done
  ASSERT_EQ(runMrac(batch, &log), 0) << log;
  EXPECT_NE(log.find("(0 up to date"), std::string::npos) << log;
  EXPECT_TRUE(fs::is_regular_file(base)) << log;
  // Another export asked for: not done either (the parameters record the exports).
  ASSERT_EQ(runMrac(batch + " --export npz", &log), 0) << log;
  EXPECT_NE(log.find("(0 up to date"), std::string::npos) << log;
  EXPECT_TRUE(fs::is_regular_file(out / "short.npz")) << log;
  ASSERT_EQ(runMrac(batch + " --export npz", &log), 0) << log;
  EXPECT_NE(log.find("1 up to date"), std::string::npos) << log;
}

// Default names beside the .h5, written through temporaries (none left; a killed export's are
// recognised as mrac's by the batch's clean-up).
TEST(Export, DefaultNamesBesideTheOutput) {
  const Demo& d = demo();
  std::string log;
  for (const char* f : {"npz", "mujoco", "ros2"})
    ASSERT_EQ(runMrac("export " + d.h5.string() + " --format " + f, &log), 0) << log;
  for (const char* name : {"demo_reach_wave.npz", "demo_reach_wave.mujoco.npz", "demo_reach_wave.mujoco.xml",
                           "demo_reach_wave.ros2.yaml", "demo_reach_wave.ros2.base_path.yaml"})
    EXPECT_TRUE(fs::is_regular_file(d.dir / name)) << name;
  for (const auto& e : fs::directory_iterator(d.dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  for (const char* name : {"a.npz.tmp-12", "a.mujoco.xml.tmp-12", "a.ros2.base_path.yaml.tmp-12"})
    EXPECT_EQ(formats::temporaryOwner(name), 12) << name;
}
