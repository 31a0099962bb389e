// Shared test helpers: named tolerances, seeded random trees, corpus lookup, files and shell commands, CSV.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "mrac/model.hpp"

namespace mrac::test {

// Named tolerances (relative unless said otherwise).
constexpr double kTightRel = 1e-10;  // two exact algorithms on the same model
constexpr double kOracleRel = 1e-9;  // against an independent library (MuJoCo)
constexpr double kFiniteDiffRel = 1e-6;  // central finite differences, step 1e-6

/// Relative difference ‖a − b‖ / max(1, ‖b‖).
template <typename A, typename B>
double relErr(const A& a, const B& b) {
  return (a - b).norm() / std::max(1.0, static_cast<double>(b.norm()));
}

/// The corpus folder (env MRAC_CORPUS_DIR overrides the CMake default), empty when absent.
inline std::string corpusDir() {
  const char* env = std::getenv("MRAC_CORPUS_DIR");
  const std::string dir = env ? env : MRAC_CORPUS_DIR;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

#define MRAC_REQUIRE_CORPUS(dir)                              \
  const std::string dir = ::mrac::test::corpusDir();          \
  if (dir.empty())                                            \
  GTEST_SKIP() << "corpus folder not found (" MRAC_CORPUS_DIR \
                  "; set MRAC_CORPUS_DIR): skipping the test on third-party data"

/// A file's bytes ("" when it cannot be read).
inline std::string fileText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// `command` through the shell (in a subshell: ulimit, trap and timeout stay inside), its stdout and
/// stderr into *output; the exit status, or -1 when a signal ended the shell.
inline int shell(const std::string& command, std::string* output = nullptr) {
  static std::atomic<int> calls{0};
  const std::filesystem::path log =
      std::filesystem::temp_directory_path() /
      ("mrac_test_sh_" + std::to_string(::getpid()) + "_" + std::to_string(calls++) + ".log");
  const int rc = std::system(("( " + command + " ) > " + log.string() + " 2>&1").c_str());
  if (output) *output = fileText(log);
  std::error_code ec;
  std::filesystem::remove(log, ec);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// The fields of CSV text (RFC 4180: quoted fields may hold commas, doubled quotes, line breaks), row
/// by row. A quote inside an unquoted field, text after a closing quote or an unterminated quoted
/// field is described in *problem (the first one; left empty when the text is well formed).
inline std::vector<std::vector<std::string>> csvRows(const std::string& text, std::string* problem = nullptr) {
  auto flag = [&](const std::string& what) {
    if (problem && problem->empty()) *problem = what;
  };
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"')
        field += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        field += c;
    } else if (c == '"') {
      if (!field.empty() || was_quoted) flag("a quote inside an unquoted field at byte " + std::to_string(i));
      quoted = was_quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field), field.clear(), was_quoted = false;
    } else if (c == '\n') {
      rows.back().push_back(field), field.clear(), was_quoted = false;
      rows.emplace_back();
    } else {
      if (was_quoted) flag("text after a closing quote at byte " + std::to_string(i));
      field += c;
    }
  }
  if (quoted) flag("unterminated quoted field");
  if (!field.empty() || !rows.back().empty()) rows.back().push_back(field);
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

/// A random tree of `n` links with revolute (random axes), continuous, prismatic and fixed joints,
/// random inertias (valid), branching at random.
inline ModelDescription randomTree(int n, unsigned seed, bool with_fixed = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.2, 1.0);
  ModelDescription d;
  d.name = "random" + std::to_string(seed);
  d.source = "random tree " + std::to_string(seed);
  auto randomRot = [&]() {
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    return q.normalized().toRotationMatrix();
  };
  for (int i = 0; i < n; ++i) {
    LinkDescription l;
    l.name = "link" + std::to_string(i);
    l.has_inertial = true;
    l.mass = pos(rng) * 3.0;
    const Eigen::Vector3d pm(pos(rng), pos(rng), pos(rng));  // principal moments: triangle inequality
    Eigen::Vector3d e(pm.y() + pm.z(), pm.x() + pm.z(), pm.x() + pm.y());
    e *= 0.1;
    const Mat3 R = randomRot();
    l.inertia = R * e.asDiagonal() * R.transpose();
    l.inertia = 0.5 * (l.inertia + l.inertia.transpose()).eval();
    l.inertial_origin = Pose(randomRot(), Vec3(u(rng), u(rng), u(rng)) * 0.2);
    d.links.push_back(l);
    if (i == 0) continue;
    JointDescription j;
    j.name = "joint" + std::to_string(i);
    j.parent = "link" + std::to_string(std::uniform_int_distribution<int>(std::max(0, i - 3), i - 1)(rng));
    j.child = l.name;
    j.origin = Pose(randomRot(), Vec3(u(rng), u(rng), u(rng)) * 0.4);
    const int kind = std::uniform_int_distribution<int>(0, 9)(rng);
    if (kind < 6) {
      j.type = JointType::Revolute;
      j.axis = Vec3(u(rng), u(rng), u(rng)).normalized();
      if (kind == 0) j.axis = Vec3::UnitX();
      if (kind == 1) j.axis = -Vec3::UnitY();
    } else if (kind == 6) {
      j.type = JointType::Continuous;
      j.axis = Vec3(u(rng), u(rng), u(rng)).normalized();
    } else if (kind == 7 || !with_fixed) {
      j.type = JointType::Prismatic;
      j.axis = Vec3(u(rng), u(rng), u(rng)).normalized();
    } else {
      j.type = JointType::Fixed;
    }
    j.has_limits = true;
    j.lower = -1.5;
    j.upper = 1.5;
    j.velocity = 5;
    j.effort = 100;
    d.joints.push_back(j);
  }
  return d;
}

inline VecX randomVector(int n, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VecX v(n);
  for (int i = 0; i < n; ++i) v(i) = u(rng) * scale;
  return v;
}

}  // namespace mrac::test
