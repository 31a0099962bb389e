// Synthetic landmark motions for the IK tests: the robot's own task frames along a known joint
// motion, so the targets are reachable exactly (or deliberately not).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "mrac/configuration.hpp"
#include "mrac/ik/capsule_distance.hpp"
#include "mrac/ik/double_support.hpp"
#include "mrac/ik/landmark_resampling.hpp"
#include "mrac/ik/torso_reference.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::test {

struct SyntheticMotionSpec {
  double duration = 4.0;  // s
  double rate = 60.0;  // mocap frames per second
  double arm_amplitude = 0.4;  // rad, upper-body joints (shrunk near limits)
  double arm_frequency = 0.4;  // Hz (each joint gets its own, around this)
  double limit_clearance = 0.2;  // rad: joints stay this far inside their limits
  Vec3 torso_amplitude = Vec3(0.03, 0.02, 0.02);  // m (x, y, z)
  Vec3 torso_angles = Vec3(0.1, 0.06, 0.05);  // rad (yaw, pitch, roll)
  double torso_frequency = 0.3;  // Hz
  double ramp = 1.0;  // s: amplitudes ramp in and out (starts and ends at rest)
  double crouch = 0.015;  // m: the torso is lowered by this (ramped) so the knees stay bent
  unsigned seed = 1;
};

/// The ground-truth joint trajectory at the mocap rate and its landmarks. Legs by double support.
struct SyntheticMotion {
  std::vector<VecX> q;
  LandmarkMotion landmarks;
  double min_clearance = 0;  // m: of the checked capsule pairs along the ground truth
};

inline SyntheticMotion syntheticMotion(const Robot& robot, const SyntheticMotionSpec& s) {
  const Model& m = robot.model;
  ik::DoubleSupport ds(robot, robot.standing_q);
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> u(0.7, 1.3), ph(0, 2 * M_PI);
  std::vector<char> is_leg(m.nj, 0);
  for (int side = 0; side < 2; ++side)
    for (int j : ds.leg(side).joints) is_leg[j] = 1;
  std::vector<double> amp(m.nj, 0), freq(m.nj, 0), phase(m.nj, 0);
  for (int j = 0; j < m.nj; ++j) {
    if (is_leg[j]) continue;
    const double q0 = robot.standing_q(7 + j);
    const double room = m.bounded[j] ? std::min(q0 - m.lower[j], m.upper[j] - q0) - s.limit_clearance : s.arm_amplitude;
    amp[j] = std::max(0.0, std::min(s.arm_amplitude, room));
    freq[j] = s.arm_frequency * u(rng);
    phase[j] = ph(rng);
  }
  SyntheticMotion out;
  out.landmarks.rate = s.rate;
  out.landmarks.source = "synthetic";
  const int n = static_cast<int>(std::lround(s.duration * s.rate)) + 1;
  VecX q = robot.standing_q;
  const Pose X0 = basePose(robot.standing_q);
  for (int k = 0; k < n; ++k) {
    const double t = k / s.rate;
    const double tr = std::min(t, s.duration - t);
    const double env = tr < s.ramp ? 0.5 * (1 - std::cos(M_PI * std::max(0.0, tr) / s.ramp)) : 1.0;
    const double w = 2 * M_PI * s.torso_frequency;
    // Offsets start at zero: sin for x, yaw, roll; 1 − cos for the others.
    const Vec3 dp(s.torso_amplitude.x() * std::sin(w * t), s.torso_amplitude.y() * std::sin(1.3 * w * t),
                  -s.torso_amplitude.z() * (1 - std::cos(0.8 * w * t)) - s.crouch);
    const Vec3 ypr(s.torso_angles(0) * std::sin(0.9 * w * t), s.torso_angles(1) * (1 - std::cos(1.1 * w * t)),
                   s.torso_angles(2) * std::sin(0.7 * w * t));
    const Pose X(X0.R * ik::zyxRotation(env * ypr), X0.p + env * dp);
    for (int j = 0; j < m.nj; ++j)
      if (!is_leg[j])
        q(7 + j) = robot.standing_q(7 + j) + env * amp[j] * std::sin(2 * M_PI * freq[j] * t + phase[j]) -
                   env * amp[j] * std::sin(phase[j]);
    ds.solve(X, q);
    out.q.push_back(q);
    out.landmarks.frames.push_back(ik::robotLandmarks(robot, q));
  }
  Data d(m);
  out.min_clearance = 1e9;
  for (const VecX& qk : out.q) {
    forwardKinematics(m, d, qk);
    for (const auto& [a, b] : robot.capsule_pairs) {
      const ResolvedCapsule& A = robot.capsules[a];
      const ResolvedCapsule& B = robot.capsules[b];
      const Pose& XA = d.oMi[A.body];
      const Pose& XB = d.oMi[B.body];
      out.min_clearance = std::min(out.min_clearance, ik::capsuleDistance(XA.act(A.p0_B), XA.act(A.p1_B), A.radius,
                                                                          XB.act(B.p0_B), XB.act(B.p1_B), B.radius)
                                                          .clearance);
    }
  }
  return out;
}

/// A reachable motion whose ground truth keeps every checked pair at least `clearance` apart:
/// tries seeds, then smaller amplitudes.
inline SyntheticMotion collisionFreeMotion(const Robot& robot, SyntheticMotionSpec s, double clearance) {
  SyntheticMotion best;
  best.min_clearance = -1e9;
  for (int shrink = 0; shrink < 6; ++shrink, s.arm_amplitude *= 0.8)
    for (unsigned seed = 1; seed <= 12; ++seed) {
      s.seed = seed;
      SyntheticMotion m = syntheticMotion(robot, s);
      if (m.min_clearance >= clearance) return m;
      if (m.min_clearance > best.min_clearance) best = std::move(m);
    }
  return best;
}

}  // namespace mrac::test
