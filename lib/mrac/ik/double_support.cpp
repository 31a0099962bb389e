#include "mrac/ik/double_support.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "mrac/configuration.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::ik {

namespace {
constexpr double kExact = 1e-9;
constexpr double kNonSquareFeet = 1e-6;  // m, rad: the soles' tolerance with legs of fewer than 6 DoF
}  // namespace

DoubleSupport::DoubleSupport(const Robot& robot, const Eigen::Ref<const VecX>& q_feet) : robot_(robot) {
  for (int s = 0; s < 2; ++s) {
    legs_[s] = makeLegChain(robot, s);
    ql_[s].resize(legs_[s].dof());
    lin_ql_[s].resize(legs_[s].dof());
    dq_[s].resize(legs_[s].dof());
    Jl_[s].resize(6, legs_[s].dof());
    qr_[s] = Eigen::HouseholderQR<LegJacobian>(6, legs_[s].dof());
  }
  square_ = legs_[0].dof() == 6 && legs_[1].dof() == 6;
  setFeet(q_feet);
}

void DoubleSupport::setFeet(const Eigen::Ref<const VecX>& q_feet) {
  const Pose X_WB = basePose(q_feet);
  for (int s = 0; s < 2; ++s) {
    gatherLeg(legs_[s], q_feet, ql_[s]);
    X_WS_[s] = X_WB * legForward(robot_.model, legs_[s], ql_[s]);
  }
}

void DoubleSupport::setSoles(const Pose& right, const Pose& left) {
  X_WS_[0] = right;
  X_WS_[1] = left;
}

void DoubleSupport::soleErrors(const Eigen::Ref<const VecX>& q, double& pe, double& re) const {
  const Model& m = robot_.model;
  const Pose X_WB = basePose(q);
  pe = re = 0;
  for (int s = 0; s < 2; ++s) {
    LegVector ql(legs_[s].dof());
    gatherLeg(legs_[s], q, ql);
    const Pose S = X_WB * legForward(m, legs_[s], ql);
    pe = std::max(pe, (S.p - X_WS_[s].p).norm());
    re = std::max(re, log3(X_WS_[s].R * S.R.transpose()).norm());
  }
}

void DoubleSupport::linearise(const Eigen::Ref<const VecX>& q) {
  const Model& m = robot_.model;
  for (int s = 0; s < 2; ++s) gatherLeg(legs_[s], q, ql_[s]);
  // It depends on the leg angles only: the rates, the rate matrix and the accelerations at one state
  // (the IK asks for them in turn) share one linearisation.
  if (linearised_ && ql_[0] == lin_ql_[0] && ql_[1] == lin_ql_[1]) return;
  linearised_ = true;
  for (int s = 0; s < 2; ++s) {
    lin_ql_[s] = ql_[s];
    S_B_[s] = legForward(m, legs_[s], ql_[s], &Jl_[s]);
    r_[s] = S_B_[s].p;
    qr_[s].compute(Jl_[s]);
    Q_[s] = qr_[s].householderQ();
  }
}

void DoubleSupport::solveLinear(const Vec6& e_B, const Vec12& b, Vec6& x_B, double damping) {
  Vec6 winv;
  winv << 1 / rotation_weight, 1 / rotation_weight, 1 / rotation_weight, 1, 1, 1;
  // Base constraints from the legs with fewer than 6 DoF.
  MatM M(0, 6);
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 12, 1> c(0);
  for (int s = 0; s < 2; ++s) {
    const int n = legs_[s].dof();
    if (n >= 6) continue;
    const int rows = 6 - n, at = static_cast<int>(M.rows());
    M.conservativeResize(at + rows, 6);
    c.conservativeResize(at + rows);
    const auto N = Q_[s].rightCols(6 - n);
    Eigen::Matrix<double, 6, 6> B = Eigen::Matrix<double, 6, 6>::Identity();
    B.block<3, 3>(3, 0) = -skew(r_[s]);
    M.middleRows(at, rows) = N.transpose() * B;
    c.segment(at, rows) = N.transpose() * b.segment<6>(6 * s);
  }
  x_B = e_B;
  if (M.rows() > 0) {
    using MatS = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 12, 12>;
    MatS S = M * winv.asDiagonal() * M.transpose();
    S.diagonal().array() += damping * std::max(1.0, S.diagonal().maxCoeff());  // symmetric stance: rows can coincide
    const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 12, 1> lambda = S.ldlt().solve(M * e_B - c);
    x_B -= winv.asDiagonal() * (M.transpose() * lambda);
  }
  for (int s = 0; s < 2; ++s) {
    Vec6 rhs = b.segment<6>(6 * s);
    rhs.head<3>() -= x_B.head<3>();
    rhs.tail<3>() -= x_B.tail<3>() + x_B.head<3>().cross(r_[s]);
    if (legs_[s].dof() <= 6)
      dq_[s] = qr_[s].solve(rhs);
    else
      dq_[s] = Jl_[s].completeOrthogonalDecomposition().solve(rhs);
  }
}

DoubleSupportResult DoubleSupport::solve(const Pose& X_WB_target, Eigen::Ref<VecX> q) {
  const Model& m = robot_.model;
  DoubleSupportResult res;
  if (square_) {
    setBasePose(X_WB_target, q);
    const Pose X_BW = X_WB_target.inverse();
    res.feet_exact = true;
    for (int s = 0; s < 2; ++s) {
      gatherLeg(legs_[s], q, ql_[s]);
      const LegIkResult r = solveLegIk(m, legs_[s], X_BW * X_WS_[s], ql_[s]);
      scatterLeg(legs_[s], ql_[s], q);
      res.feet_exact &= r.position_error <= kExact && r.rotation_error <= kExact;
      res.foot_position_error = std::max(res.foot_position_error, r.position_error);
      res.foot_rotation_error = std::max(res.foot_rotation_error, r.rotation_error);
      res.iterations = std::max(res.iterations, r.iterations);
      for (int k = 0; k < legs_[s].dof(); ++k)
        if (ql_[s](k) <= legs_[s].lower[k] || ql_[s](k) >= legs_[s].upper[k]) res.within_limits = false;
    }
    res.torso_exact = true;
    return res;
  }
  // Legs with fewer DoF: Levenberg–Marquardt on the penalty objective, then on the feet alone.
  return solveNonSquare(X_WB_target, q);
}

DoubleSupportResult DoubleSupport::solveNonSquare(const Pose& X_T, Eigen::Ref<VecX> q) {
  DoubleSupportResult res;
  Pose X_WB = basePose(q);
  Vec6 x_B;
  const int max_it = gn_iterations;
  for (int it = 0; it <= max_it; ++it) {
    linearise(q);
    Vec12 b;
    res.foot_position_error = res.foot_rotation_error = 0;
    for (int s = 0; s < 2; ++s) {
      const Pose S = X_WB * S_B_[s];
      const Vec3 er = log3(X_WS_[s].R * S.R.transpose()), ep = X_WS_[s].p - S.p;
      b.segment<3>(6 * s) = X_WB.R.transpose() * er;
      b.segment<3>(6 * s + 3) = X_WB.R.transpose() * ep;
      res.foot_position_error = std::max(res.foot_position_error, ep.norm());
      res.foot_rotation_error = std::max(res.foot_rotation_error, er.norm());
    }
    Vec6 e_B;
    e_B.head<3>() = log3(X_WB.R.transpose() * X_T.R);
    e_B.tail<3>() = X_WB.R.transpose() * (X_T.p - X_WB.p);
    res.torso_rotation_error = e_B.head<3>().norm();
    res.torso_position_error = e_B.tail<3>().norm();
    res.iterations = it;
    if (it == max_it) break;
    solveLinear(e_B, b, x_B, constraint_damping);
    double step = x_B.cwiseAbs().maxCoeff();
    for (int s = 0; s < 2; ++s) step = std::max(step, dq_[s].cwiseAbs().maxCoeff());
    if (res.foot_position_error < 1e-12 && res.foot_rotation_error < 1e-12 && step < 1e-12) break;
    const double scale = step > 0.1 ? 0.1 / step : 1.0;
    X_WB.p += X_WB.R * (scale * x_B.tail<3>());
    X_WB.R = X_WB.R * exp3(scale * x_B.head<3>());
    for (int s = 0; s < 2; ++s) {
      for (int k = 0; k < legs_[s].dof(); ++k) {
        const double v = ql_[s](k) + scale * dq_[s](k);
        ql_[s](k) = std::min(legs_[s].upper[k], std::max(legs_[s].lower[k], v));
        if (v < legs_[s].lower[k] || v > legs_[s].upper[k]) res.within_limits = false;
      }
      scatterLeg(legs_[s], ql_[s], q);
    }
    setBasePose(X_WB, q);
  }
  res.feet_exact = res.foot_position_error <= kNonSquareFeet && res.foot_rotation_error <= kNonSquareFeet;
  res.torso_exact = res.torso_position_error <= kExact && res.torso_rotation_error <= kExact;
  return res;
}

void DoubleSupport::velocities(const Eigen::Ref<const VecX>& q, const Vec6& v_B, Eigen::Ref<VecX> v) {
  const Vec6 rest[2] = {Vec6::Zero(), Vec6::Zero()};
  velocities(q, v_B, rest, v);
}

void DoubleSupport::velocities(const Eigen::Ref<const VecX>& q, const Vec6& v_B, const Vec6 sole_twist[2],
                               Eigen::Ref<VecX> v) {
  linearise(q);
  const Mat3 R = basePose(q).R;
  Vec12 b;
  for (int s = 0; s < 2; ++s) {
    b.segment<3>(6 * s) = R.transpose() * sole_twist[s].head<3>();
    b.segment<3>(6 * s + 3) = R.transpose() * sole_twist[s].tail<3>();
  }
  Vec6 x_B;
  solveLinear(v_B, b, x_B, 1e-13);
  v.head<6>() = x_B;
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < legs_[s].dof(); ++k) v(legs_[s].v_index[k]) = dq_[s](k);
}

void DoubleSupport::legRateMatrix(const Eigen::Ref<const VecX>& q, Eigen::Ref<MatX> L) {
  linearise(q);
  if (square_) {
    // No base constraints: x_B = e_c for column c, so solveLinear's right-hand sides are the columns of
    // −[I 0; −[r]× I] (rhs = −[x_rot; x_trans + x_rot × r]): one solve per leg with the six at once.
    for (int s = 0; s < 2; ++s) {
      Mat6 rhs = -Mat6::Identity();
      rhs.block<3, 3>(3, 0) = skew(r_[s]);
      L.middleRows(s == 0 ? 0 : legs_[0].dof(), 6) = qr_[s].solve(rhs);
    }
    return;
  }
  Vec6 x_B;
  for (int c = 0; c < 6; ++c) {
    solveLinear(Vec6::Unit(c), Vec12::Zero(), x_B, 1e-13);
    L.col(c).head(legs_[0].dof()) = dq_[0];
    L.col(c).segment(legs_[0].dof(), legs_[1].dof()) = dq_[1];
  }
}

void DoubleSupport::accelerations(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, const Vec6& a_B,
                                  Eigen::Ref<VecX> a, Data& data) {
  const Vec6 rest[2] = {Vec6::Zero(), Vec6::Zero()};
  accelerations(q, v, a_B, rest, a, data);
}

void DoubleSupport::accelerations(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v, const Vec6& a_B,
                                  const Vec6 sole_acceleration[2], Eigen::Ref<VecX> a, Data& data) {
  const Model& m = robot_.model;
  // Bias: the soles' classical accelerations with zero base and leg accelerations (J̇q̇).
  a.head<6>().setZero();
  for (int s = 0; s < 2; ++s)
    for (int iv : legs_[s].v_index) a(iv) = 0.0;
  forwardKinematics(m, data, q, v, a);
  const Mat3& R = data.oMi[0].R;
  Vec12 b;
  for (int s = 0; s < 2; ++s) {
    const Vec6 bias = frameClassicalAcceleration(m, data, legs_[s].sole_frame);
    b.segment<3>(6 * s) = R.transpose() * (sole_acceleration[s].head<3>() - bias.head<3>());
    b.segment<3>(6 * s + 3) = R.transpose() * (sole_acceleration[s].tail<3>() - bias.tail<3>());
  }
  linearise(q);
  Vec6 x_B;
  solveLinear(a_B, b, x_B, 1e-13);
  a.head<6>() = x_B;
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < legs_[s].dof(); ++k) a(legs_[s].v_index[k]) = dq_[s](k);
}

}  // namespace mrac::ik
