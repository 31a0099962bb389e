#include "mrac/ik/leg_ik.hpp"

#include <algorithm>
#include <cmath>

#include "mrac/kinematics.hpp"

namespace mrac::ik {

LegChain makeLegChain(const Robot& robot, int side) {
  const Model& m = robot.model;
  const ResolvedFoot& foot = robot.feet[side];
  LegChain leg;
  leg.side = side;
  leg.foot_body = foot.body;
  leg.sole_frame = foot.sole_frame;
  leg.X_foot_sole = m.frames[foot.sole_frame].placement;
  const char* field = side == kRight ? "feet.right.leg_joints" : "feet.left.leg_joints";
  for (int b = foot.body; b > 0; b = m.parent[b]) {
    const int j = b - 1;
    if (std::find(foot.leg_joints.begin(), foot.leg_joints.end(), j) == foot.leg_joints.end())
      throw ConfigError(robot.config.source + ": " + field + ": joint '" + m.joint_name[b] +
                        "' moves the foot but is not a leg joint (the leg IK needs the feet hung from the base by the "
                        "leg joints only)");
    leg.bodies.push_back(b);
  }
  std::reverse(leg.bodies.begin(), leg.bodies.end());
  if (leg.dof() > kMaxLegDof)
    throw ConfigError(robot.config.source + ": " + field + ": " + std::to_string(leg.dof()) + " joints, at most " +
                      std::to_string(kMaxLegDof) + " supported");
  for (int b : leg.bodies) {
    const int j = b - 1;
    leg.joints.push_back(j);
    leg.q_index.push_back(m.jointQ(j));
    leg.v_index.push_back(m.jointV(j));
    leg.lower.push_back(m.bounded[j] ? m.lower[j] : -1e10);
    leg.upper.push_back(m.bounded[j] ? m.upper[j] : 1e10);
    leg.velocity_limit.push_back(robot.velocity_bound[j]);
  }
  leg.knee = foot.knee;
  const double standing = robot.standing_q(leg.q_index[leg.knee]);
  leg.knee_sign = standing < 0 ? -1.0 : 1.0;
  return leg;
}

Pose legForward(const Model& model, const LegChain& leg, const LegVector& q, LegJacobian* J) {
  const int n = leg.dof();
  // Body placements in the base frame along the chain (the chain is a path: each parent precedes).
  Pose P[kMaxLegDof];
  Transform X;
  for (int k = 0; k < n; ++k) {
    const int i = leg.bodies[k];
    jointTransform(model, i, q(k), X);
    const Pose parent = k == 0 ? Pose() : P[k - 1];
    P[k].R.noalias() = parent.R * X.E.transpose();
    P[k].p.noalias() = parent.R * X.r;
    P[k].p += parent.p;
  }
  const Pose S = P[n - 1] * leg.X_foot_sole;
  if (J) {
    J->resize(6, n);
    for (int k = 0; k < n; ++k) {
      const Vec3 z = P[k].R.col(2);
      if (model.joint_type[leg.bodies[k]] == JointType::Prismatic) {
        J->col(k).head<3>().setZero();
        J->col(k).tail<3>() = z;
      } else {
        J->col(k).head<3>() = z;
        J->col(k).tail<3>() = z.cross(S.p - P[k].p);
      }
    }
  }
  return S;
}

LegIkResult solveLegIk(const Model& model, const LegChain& leg, const Pose& X_BS_target, LegVector& q,
                       const LegIkOptions& o) {
  const int n = leg.dof();
  LegIkResult res;
  LegJacobian J(6, n);
  Vec6 w;
  w << o.rotation_weight, o.rotation_weight, o.rotation_weight, 1, 1, 1;
  using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxLegDof, kMaxLegDof>;
  MatN A(n, n);
  LegVector b(n), dq(n);
  for (int it = 0; it <= o.max_iterations; ++it) {
    const Pose S = legForward(model, leg, q, &J);
    Vec6 e;
    e.head<3>() = log3(X_BS_target.R * S.R.transpose());
    e.tail<3>() = X_BS_target.p - S.p;
    res.rotation_error = e.head<3>().norm();
    res.position_error = e.tail<3>().norm();
    res.iterations = it;
    if (res.position_error <= o.tolerance && res.rotation_error <= o.tolerance) {
      res.converged = true;
      return res;
    }
    if (it == o.max_iterations) break;
    const Vec6 we = w.cwiseProduct(e);
    A.noalias() = J.transpose() * w.asDiagonal() * J;
    A.diagonal().array() += e.dot(we) + o.damping;
    b.noalias() = J.transpose() * we;
    dq = A.ldlt().solve(b);
    const double big = dq.cwiseAbs().maxCoeff();
    if (big > o.max_step) dq *= o.max_step / big;
    for (int k = 0; k < n; ++k) q(k) = std::min(leg.upper[k], std::max(leg.lower[k], q(k) + dq(k)));
  }
  // Square legs reach the target to rounding; report convergence within 1e-10 (m, rad) as well.
  res.converged = res.position_error <= 1e-10 && res.rotation_error <= 1e-10;
  return res;
}

void gatherLeg(const LegChain& leg, const Eigen::Ref<const VecX>& q, LegVector& q_leg) {
  q_leg.resize(leg.dof());  // fixed maximum size: no allocation
  for (int k = 0; k < leg.dof(); ++k) q_leg(k) = q(leg.q_index[k]);
}

void scatterLeg(const LegChain& leg, const LegVector& q_leg, Eigen::Ref<VecX> q) {
  for (int k = 0; k < leg.dof(); ++k) q(leg.q_index[k]) = q_leg(k);
}

}  // namespace mrac::ik
