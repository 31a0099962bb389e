// A synthetic whole-body reference for filter tests: analytic upper-body and torso motion, legs
// solved so the soles stay where they are in the standing posture (Newton on positions, eq. 19-20
// for velocities and accelerations).
#pragma once

#include <cmath>
#include <functional>

#include "mrac/configuration.hpp"
#include "mrac/filter/force_distribution.hpp"
#include "mrac/filter/support_region.hpp"
#include "mrac/filter/torso_motion.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/robot.hpp"

namespace mrac::test {

struct ReferenceStep {
  VecX q, v, a;
};

// Upper-body joint j at time t: q = q0 + A sin(ω t + φ).
struct Wave {
  int joint;
  double amp, omega, phase;
};

inline void solveLegs(const Robot& r, Data& d, const Pose soles[2], VecX& q, VecX& v, VecX& a) {
  const Model& m = r.model;
  Mat6X J(6, m.nv);
  for (int it = 0; it < 50; ++it) {
    forwardKinematics(m, d, q);
    double err = 0;
    for (int s = 0; s < 2; ++s) {
      const int f = r.feet[s].sole_frame;
      const Vec6 e = torsoError(framePlacement(m, d, f), soles[s]);
      err = std::max(err, e.norm());
      frameJacobian(m, d, f, J);
      const auto& legs = r.feet[s].leg_joints;
      MatX Jl(6, legs.size());
      for (size_t k = 0; k < legs.size(); ++k) Jl.col(k) = J.col(6 + legs[k]);
      const VecX dq = Jl.completeOrthogonalDecomposition().solve(e);
      for (size_t k = 0; k < legs.size(); ++k) q(7 + legs[k]) += dq(k);
    }
    if (err < 1e-13) break;
  }
  // Velocities and accelerations of the legs with fixed feet.
  for (int pass = 0; pass < 2; ++pass) {
    forwardKinematics(m, d, q, v, pass == 0 ? d.zero_nv : a);
    for (int s = 0; s < 2; ++s) {
      const int f = r.feet[s].sole_frame;
      frameJacobian(m, d, f, J);
      const auto& legs = r.feet[s].leg_joints;
      MatX Jl(6, legs.size());
      for (size_t k = 0; k < legs.size(); ++k) Jl.col(k) = J.col(6 + legs[k]);
      if (pass == 0) {
        Vec6 rhs = -(J.leftCols<6>() * v.head<6>());
        for (int k = 0; k < m.nj; ++k)
          if (std::find(legs.begin(), legs.end(), k) == legs.end()) rhs -= J.col(6 + k) * v(6 + k);
        for (size_t k = 0; k < legs.size(); ++k) v(6 + legs[k]) = 0;
        const VecX qd = Jl.completeOrthogonalDecomposition().solve(rhs);
        for (size_t k = 0; k < legs.size(); ++k) v(6 + legs[k]) = qd(k);
      } else {
        // J a + J̇ v = 0 → J_leg q̈_leg = −(J_base a_base + J̇ v)
        for (size_t k = 0; k < legs.size(); ++k) a(6 + legs[k]) = 0;
        const Vec6 acc0 = frameClassicalAcceleration(m, d, f);  // with leg q̈ = 0
        const VecX qdd = Jl.completeOrthogonalDecomposition().solve(Vec6(-acc0));
        for (size_t k = 0; k < legs.size(); ++k) a(6 + legs[k]) = qdd(k);
      }
    }
  }
}

/// Reference at time t: waves on upper-body joints, torso translation p(t) = p0 + A_t sin(ω_t t).
inline ReferenceStep referenceAt(const Robot& r, Data& d, const std::vector<Wave>& waves, const Vec3& torso_amp,
                                 double torso_omega, double t) {
  const Model& m = r.model;
  ReferenceStep s{r.standing_q, VecX::Zero(m.nv), VecX::Zero(m.nv)};
  for (const Wave& w : waves) {
    s.q(7 + w.joint) += w.amp * std::sin(w.omega * t + w.phase);
    s.v(6 + w.joint) = w.amp * w.omega * std::cos(w.omega * t + w.phase);
    s.a(6 + w.joint) = -w.amp * w.omega * w.omega * std::sin(w.omega * t + w.phase);
  }
  const Pose X0 = basePose(r.standing_q);
  s.q.head<3>() = X0.p + torso_amp * std::sin(torso_omega * t);
  const Vec3 pd = torso_amp * torso_omega * std::cos(torso_omega * t);
  const Vec3 pdd = -torso_amp * torso_omega * torso_omega * std::sin(torso_omega * t);
  s.v.segment<3>(3) = X0.R.transpose() * pd;  // no rotation: body twist linear = Rᵀ ṗ
  s.a.segment<3>(3) = X0.R.transpose() * pdd;
  forwardKinematics(m, d, r.standing_q);
  const Pose soles[2] = {framePlacement(m, d, r.feet[0].sole_frame), framePlacement(m, d, r.feet[1].sole_frame)};
  solveLegs(r, d, soles, s.q, s.v, s.a);
  return s;
}

/// Feet of a robot at its standing posture, optionally with the left foot moved forward.
inline void feetOf(const Robot& r, double left_forward, FootContact feet[2]) {
  const Model& m = r.model;
  Data d(m);
  forwardKinematics(m, d, r.standing_q);
  for (int s = 0; s < 2; ++s) {
    feet[s].in_contact = true;
    feet[s].ankle = framePlacement(m, d, r.feet[s].ankle_frame);
    feet[s].sole = framePlacement(m, d, r.feet[s].sole_frame);
    if (s == kLeft) {
      feet[s].ankle.p.x() += left_forward;
      feet[s].sole.p.x() += left_forward;
    }
    Vec2 v[8];
    int n = 0;
    for (const auto& c : r.config.feet[s].sole_polygon) v[n++] = feet[s].sole.act(Vec3(c.x(), c.y(), 0)).head<2>();
    feet[s].sole_polygon = ConvexPolygon::hull(v, n);
  }
}

inline Vec6 sumWrenches(const Distribution& d) { return d.foot[0].wrench_world() + d.foot[1].wrench_world(); }

}  // namespace mrac::test
