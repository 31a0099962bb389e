// Shared test helpers: named tolerances, seeded random trees, corpus lookup.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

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
