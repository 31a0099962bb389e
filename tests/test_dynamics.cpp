// Identities of the dynamics core on seeded random trees (RigidBodyDynamics.jl / Pinocchio style):
// ID vs FD, mass matrix from RNEA columns vs CRBA, kinetic energy, power balance, Ṁ − 2C skew,
// Jacobians and J̇q̇ against central finite differences, CoM, centroidal momentum, f_t = 0.
#include <Eigen/Eigenvalues>
#include <random>

#include "mrac/aba.hpp"
#include "mrac/centroidal.hpp"
#include "mrac/com.hpp"
#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;
using test::kFiniteDiffRel;
using test::kTightRel;
using test::relErr;

namespace {

struct Case {
  Model model;
  VecX q, v, a;
};

constexpr int kTrees = 12;
constexpr int kStatesPerTree = 20;
constexpr double kFdStep = 1e-6;

std::vector<Case> cases() {
  std::vector<Case> out;
  for (int t = 0; t < kTrees; ++t) {
    const Model m = compileModel(test::randomTree(4 + 3 * t, 100 + t));
    std::mt19937 rng(1000 + t);
    for (int s = 0; s < kStatesPerTree; ++s)
      out.push_back(
          {m, randomConfiguration(m, rng), test::randomVector(m.nv, rng, 2.0), test::randomVector(m.nv, rng, 3.0)});
  }
  return out;
}

double kineticEnergyFromBodies(const Model& m, Data& d, const VecX& q, const VecX& v) {
  forwardKinematics(m, d, q, v);
  double T = 0;
  for (int i = 0; i < m.nb; ++i) T += 0.5 * d.v[i].dot(m.inertia[i] * d.v[i]);
  return T;
}

}  // namespace

TEST(Dynamics, ForwardOfInverseIsIdentity) {
  for (const auto& c : cases()) {
    Data d(c.model);
    const VecX tau = rnea(c.model, d, c.q, c.v, c.a);
    const VecX qdd = aba(c.model, d, c.q, c.v, tau);
    EXPECT_LT(relErr(qdd, c.a), 1e-8) << c.model.name;
  }
}

TEST(Dynamics, ForwardOfInverseWithExternalForces) {
  for (const auto& c : cases()) {
    Data d(c.model);
    std::mt19937 rng(7);
    std::vector<Vec6> fext(c.model.nb, Vec6::Zero());
    for (auto& f : fext) f = test::randomVector(6, rng, 10.0);
    const VecX tau = rnea(c.model, d, c.q, c.v, c.a, fext);
    const VecX qdd = aba(c.model, d, c.q, c.v, tau, fext);
    EXPECT_LT(relErr(qdd, c.a), 1e-8);
  }
}

// The filter's shortcuts: RNEA on the kinematics already in Data (bit for bit the same numbers), and
// the external wrenches added afterwards along their bodies' paths (the same to rounding).
TEST(Dynamics, RneaOnHeldKinematicsAndExternalForcesAddedAfterwards) {
  for (const auto& c : cases()) {
    Data d(c.model), e(c.model);
    std::mt19937 rng(11);
    std::vector<Vec6> fext(c.model.nb, Vec6::Zero());
    for (int b = 0; b < c.model.nb; b += 3) fext[b] = test::randomVector(6, rng, 10.0);
    const VecX tau_free = rnea(c.model, d, c.q, c.v, c.a);
    const VecX tau_ext = rnea(c.model, d, c.q, c.v, c.a, fext);
    forwardKinematics(c.model, e, c.q);
    EXPECT_TRUE(rneaAtKinematics(c.model, e, c.v, c.a) == tau_free) << c.model.name;
    EXPECT_TRUE(rneaAtKinematics(c.model, e, c.v, c.a, fext) == tau_ext) << c.model.name;
    rneaAtKinematics(c.model, e, c.v, c.a);
    addExternalForces(c.model, e, fext);
    EXPECT_LT(relErr(e.tau, tau_ext), kTightRel) << c.model.name;
    EXPECT_GT(relErr(tau_free, tau_ext), 1e-3);  // the wrenches matter
  }
  Data d(cases().front().model);
  EXPECT_THROW(addExternalForces(cases().front().model, d, std::vector<Vec6>(1)), std::invalid_argument);
}

// Vectors of the wrong size and a Data of another model are refused at the entry points with what was
// expected (Pinocchio's argument checks), not read past their ends.
TEST(Dynamics, WrongSizesAreRefusedAtTheEntryPoints) {
  const auto all = cases();
  const Case& c = all.front();
  const Model& m = c.model;
  Data d(m);
  const VecX q = c.q, v = c.v, a = c.a;
  const VecX q_short = q.head(m.nq - 1), v_long = VecX::Zero(m.nv + 1);
  auto expectRefused = [](auto&& call, const std::string& what) {
    try {
      call();
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
    }
  };
  expectRefused([&] { rnea(m, d, q_short, v, a); }, "rnea: q has");
  expectRefused([&] { rnea(m, d, q, v_long, a); }, "rnea: v has");
  expectRefused([&] { rnea(m, d, q, v, v_long); }, "rnea: a has");
  expectRefused([&] { rneaAtKinematics(m, d, v, v_long); }, "rnea: a has");
  expectRefused([&] { forwardKinematics(m, d, q_short); }, "forwardKinematics: q has");
  expectRefused([&] { forwardKinematics(m, d, q, v_long); }, "forwardKinematics: v has");
  expectRefused([&] { crba(m, d, q_short); }, "forwardKinematics: q has");
  expectRefused([&] { aba(m, d, q, v, v_long); }, "aba: tau has");
  expectRefused([&] { computedZmp(m, d, q, v_long, a); }, "rnea: v has");
  Mat6X J = Mat6X::Zero(6, m.nv);
  forwardKinematics(m, d, q);
  expectRefused([&] { frameJacobian(m, d, static_cast<int>(m.frames.size()), J); }, "is not a frame");
  const Model other = all.back().model;  // a larger tree
  ASSERT_NE(other.nb, m.nb);
  expectRefused([&] { rnea(other, d, all.back().q, all.back().v, all.back().a); }, "made for another model");
  EXPECT_NO_THROW(rnea(m, d, q, v, a));
}

TEST(Dynamics, MassMatrixFromRneaColumnsEqualsCrba) {
  for (const auto& c : cases()) {
    Data d(c.model);
    const int nv = c.model.nv;
    const VecX zero = VecX::Zero(nv);
    const VecX g = rnea(c.model, d, c.q, zero, zero);
    MatX M(nv, nv);
    for (int k = 0; k < nv; ++k) M.col(k) = rnea(c.model, d, c.q, zero, VecX::Unit(nv, k)) - g;
    const MatX& H = crba(c.model, d, c.q);
    EXPECT_LT(relErr(H, M), kTightRel);
    EXPECT_LT(relErr(H, MatX(H.transpose())), kTightRel);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatX>(H).eigenvalues().minCoeff(), 0.0);
  }
}

TEST(Dynamics, KineticEnergy) {
  for (const auto& c : cases()) {
    Data d(c.model);
    const MatX H = crba(c.model, d, c.q);
    EXPECT_NEAR(0.5 * c.v.dot(H * c.v), kineticEnergyFromBodies(c.model, d, c.q, c.v),
                kTightRel * (1 + 0.5 * c.v.dot(H * c.v)));
  }
}

// vᵀ (C v) = ½ vᵀ Ṁ v: the work-energy balance (Ṁ by central differences along v).
TEST(Dynamics, PowerBalance) {
  for (const auto& c : cases()) {
    Data d(c.model);
    const VecX zero = VecX::Zero(c.model.nv);
    const VecX g = rnea(c.model, d, c.q, zero, zero);  // copy: rnea returns data.tau
    const VecX Cv = rnea(c.model, d, c.q, c.v, zero) - g;
    VecX qp(c.model.nq), qm(c.model.nq);
    integrate(c.model, c.q, c.v, kFdStep, qp);
    integrate(c.model, c.q, c.v, -kFdStep, qm);
    const MatX Mdot = (MatX(crba(c.model, d, qp)) - MatX(crba(c.model, d, qm))) / (2 * kFdStep);
    const double lhs = c.v.dot(Cv), rhs = 0.5 * c.v.dot(Mdot * c.v);
    EXPECT_NEAR(lhs, rhs, kFiniteDiffRel * (1 + std::abs(rhs)));
  }
}

// Ṁ − 2C is skew on the joint coordinates (base at rest), with C the Christoffel form obtained by
// polarising the velocity product of rnea.
TEST(Dynamics, MdotMinusTwoCIsSkew) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    const int nv = m.nv, nj = m.nj;
    VecX v = c.v;
    v.head<6>().setZero();
    const VecX zero = VecX::Zero(nv);
    const VecX g = rnea(m, d, c.q, zero, zero);
    auto quad = [&](const VecX& x) { return VecX(rnea(m, d, c.q, x, zero) - g); };
    MatX C(nj, nj);
    for (int k = 0; k < nj; ++k) {
      const VecX e = VecX::Unit(nv, 6 + k);
      C.col(k) = ((quad(e + v) - quad(e - v)) / 4.0).tail(nj);  // bilinear b(e_k, v)
    }
    VecX qp(m.nq), qm(m.nq);
    integrate(m, c.q, v, kFdStep, qp);
    integrate(m, c.q, v, -kFdStep, qm);
    const MatX Mdot = ((MatX(crba(m, d, qp)) - MatX(crba(m, d, qm))) / (2 * kFdStep)).bottomRightCorner(nj, nj);
    const MatX S = Mdot - 2 * C;
    EXPECT_LT((S + S.transpose()).norm(), kFiniteDiffRel * (1 + Mdot.norm())) << m.name;
  }
}

TEST(Dynamics, FrameJacobianAgainstFiniteDifferences) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    VecX qp(m.nq), qm(m.nq);
    integrate(m, c.q, c.v, kFdStep, qp);
    integrate(m, c.q, c.v, -kFdStep, qm);
    for (size_t f = 0; f < m.frames.size(); ++f) {
      forwardKinematics(m, d, qp);
      const Pose Xp = framePlacement(m, d, f);
      forwardKinematics(m, d, qm);
      const Pose Xm = framePlacement(m, d, f);
      Vec6 fd;
      fd.head<3>() = log3(Xp.R * Xm.R.transpose()) / (2 * kFdStep);
      fd.tail<3>() = (Xp.p - Xm.p) / (2 * kFdStep);
      forwardKinematics(m, d, c.q, c.v);
      const Vec6 Jv = frameJacobian(m, d, f) * c.v;
      EXPECT_LT(relErr(Jv, fd), kFiniteDiffRel);
      EXPECT_LT(relErr(frameVelocity(m, d, f), Jv), kTightRel);
    }
  }
}

TEST(Dynamics, JdotQdotAgainstFiniteDifferences) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    VecX qp(m.nq), qm(m.nq);
    integrate(m, c.q, c.v, kFdStep, qp);
    integrate(m, c.q, c.v, -kFdStep, qm);
    for (size_t f = 0; f < m.frames.size(); ++f) {
      forwardKinematics(m, d, qp);
      const Vec6 Jp = frameJacobian(m, d, f) * c.v;
      forwardKinematics(m, d, qm);
      const Vec6 Jm = frameJacobian(m, d, f) * c.v;
      const Vec6 fd = (Jp - Jm) / (2 * kFdStep);
      EXPECT_LT(relErr(frameJdotQdot(m, d, c.q, c.v, f), fd), kFiniteDiffRel);
      // With accelerations: classical acceleration = J a + J̇ q̇.
      forwardKinematics(m, d, c.q, c.v, c.a);
      const Vec6 acc = frameClassicalAcceleration(m, d, f);
      const Vec6 Ja = frameJacobian(m, d, f) * c.a;
      EXPECT_LT(relErr(acc, Vec6(Ja + fd)), kFiniteDiffRel);
    }
  }
}

TEST(Dynamics, CenterOfMassAndJacobian) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    VecX qp(m.nq), qm(m.nq);
    integrate(m, c.q, c.v, kFdStep, qp);
    integrate(m, c.q, c.v, -kFdStep, qm);
    const Vec3 cp = centerOfMass(m, d, qp), cm = centerOfMass(m, d, qm);
    const Vec3 J = comJacobian(m, d, c.q) * c.v;
    EXPECT_LT(relErr(J, Vec3((cp - cm) / (2 * kFdStep))), kFiniteDiffRel);
    // CoM from frames: Σ m_i (oMi · c_i) / M.
    forwardKinematics(m, d, c.q);
    Vec3 s = Vec3::Zero();
    for (int i = 0; i < m.nb; ++i) s += m.inertia[i].m * d.oMi[i].act(m.inertia[i].com());
    EXPECT_LT(relErr(centerOfMass(m, d, c.q), Vec3(s / m.total_mass)), kTightRel);
  }
}

TEST(Dynamics, CentroidalMomentum) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    const Vec6 h = centroidalMomentum(m, d, c.q, c.v);
    const Mat6X A = centroidalMomentumMatrix(m, d, c.q);
    EXPECT_LT(relErr(Vec6(A * c.v), h), kTightRel);
    // Linear momentum = M ċ.
    const Vec3 cdot = comJacobian(m, d, c.q) * c.v;
    EXPECT_LT(relErr(Vec3(h.tail<3>()), Vec3(m.total_mass * cdot)), kTightRel);
    // Rate of change of momentum = net external force (free space: gravity): ḣ_lin = M g + f_t,world.
  }
}

// Split the net ground wrench the motion needs between two bodies: the base force f_t vanishes.
TEST(Dynamics, ConsistentExternalForcesZeroTheBaseForce) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    if (m.nb < 3) continue;
    Data d(m);
    const ZmpResult z = computedZmp(m, d, c.q, c.v, c.a);
    std::vector<Vec6> fext(m.nb, Vec6::Zero());
    fext[m.nb - 1] = 0.3 * z.f_net;
    fext[m.nb / 2] += 0.7 * z.f_net;
    const VecX tau = rnea(m, d, c.q, c.v, c.a, fext);
    EXPECT_LT(tau.head<6>().norm(), kTightRel * (1 + z.f_net.norm()));
  }
}

// The base entry of RNEA in world coordinates is the rate of change of momentum minus gravity.
TEST(Dynamics, NetWrenchIsMomentumRate) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    VecX qp(m.nq), qm(m.nq);
    const double h = kFdStep;
    integrate(m, c.q, c.v, h, qp);
    integrate(m, c.q, c.v, -h, qm);
    const VecX vp = c.v + h * c.a, vm = c.v - h * c.a;
    // Momentum about the world origin = centroidal momentum shifted.
    auto momentumAtOrigin = [&](const VecX& q, const VecX& v) {
      const Vec6 hg = centroidalMomentum(m, d, q, v);
      Vec6 h0 = hg;
      h0.head<3>() += d.com.cross(hg.tail<3>());
      return h0;
    };
    const Vec6 hdot = (momentumAtOrigin(qp, vp) - momentumAtOrigin(qm, vm)) / (2 * h);
    const ZmpResult z = computedZmp(m, d, c.q, c.v, c.a);
    const Vec3 com = centerOfMass(m, d, c.q);
    Vec6 gravity_wrench = wrenchAtWorldOrigin(com, m.total_mass * m.gravity, Vec3::Zero());
    EXPECT_LT(relErr(Vec6(z.f_net + gravity_wrench), hdot), 1e-5);
  }
}

TEST(Dynamics, StaticZmpIsCoMProjection) {
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    const VecX zero = VecX::Zero(m.nv);
    const ZmpResult z = computedZmp(m, d, c.q, zero, zero);
    const Vec3 com = centerOfMass(m, d, c.q);
    ASSERT_TRUE(z.supported);
    EXPECT_NEAR(z.p.x(), com.x(), 1e-12 * (1 + com.norm()));
    EXPECT_NEAR(z.p.y(), com.y(), 1e-12 * (1 + com.norm()));
    EXPECT_NEAR(z.f_net(5), m.total_mass * 9.81, 1e-9);
  }
}

TEST(Dynamics, BaseArticulatedInertiaMapsBaseForceToBaseAcceleration) {
  // With free joints (τ = 0) and zero velocity, a base force Δf produces Δa = I_A⁻¹ Δf.
  for (const auto& c : cases()) {
    const Model& m = c.model;
    Data d(m);
    const VecX zero = VecX::Zero(m.nv);
    const Mat6 IA = baseArticulatedInertia(m, d, c.q);
    VecX tau = VecX::Zero(m.nv);
    const VecX a0 = aba(m, d, c.q, zero, tau);
    tau.head<6>() << 1, -2, 3, 4, -5, 6;
    const VecX a1 = aba(m, d, c.q, zero, tau);
    EXPECT_LT(relErr(Vec6((a1 - a0).head<6>()), Vec6(IA.ldlt().solve(Vec6(tau.head<6>())))), 1e-9);
  }
}
