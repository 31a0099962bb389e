#include "mrac/filter/mrac_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mrac/aba.hpp"
#include "mrac/argument_checks.hpp"
#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/filter/force_distribution_optimal.hpp"
#include "mrac/filter/synchronisation.hpp"
#include "mrac/jacobian.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/rnea.hpp"

namespace mrac {

const char* filterModeName(FilterMode m) {
  switch (m) {
    case FilterMode::Tracking: return "tracking";
    case FilterMode::Modifying: return "modifying";
    case FilterMode::Synchronising: return "synchronising";
  }
  return "?";
}

namespace {
constexpr double kInsideTol = 1e-7;  // [m] a ZMP this close to the shrunk boundary counts as inside

// Eq. 24-25: the net wrench with the ZMP moved to p_m, the same normal force and the same moment
// about the torso origin p_t. f_net about the world origin; returns the modified wrench, same convention.
Vec6 modifiedNetWrench(const Vec6& f_net, const Vec3& p, const Vec3& p_m, const Vec3& p_t) {
  const Vec3 f = f_net.tail<3>();
  const double n_z = verticalMomentAbout(f_net, p);
  const Vec3 r = p - p_t, rm = p_m - p_t;
  const Vec3 b = r.cross(f) + Vec3(0, 0, n_z);
  Vec3 fm;
  fm.z() = f.z();
  fm.y() = (rm.y() * f.z() - b.x()) / rm.z();
  fm.x() = (b.y() + rm.x() * f.z()) / rm.z();
  const double n_m = b.z() - rm.x() * fm.y() + rm.y() * fm.x();
  return wrenchAtWorldOrigin(p_m, fm, Vec3(0, 0, n_m));
}
}  // namespace

void validateFilterOptions(const Robot& robot, const FilterOptions& o) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("filter options: " + what); };
  auto num = [](double x) {
    std::ostringstream os;
    os << x;
    return os.str();
  };
  if (!(o.dt > 0) || !std::isfinite(o.dt)) fail("dt = " + num(o.dt) + " s must be positive and finite");
  if (!(o.support_margin >= 0) || !std::isfinite(o.support_margin))
    fail("support_margin = " + num(o.support_margin) + " m must be non-negative and finite");
  if (!(o.min_normal_force >= 0) || !std::isfinite(o.min_normal_force))
    fail("min_normal_force = " + num(o.min_normal_force) + " N must be non-negative and finite");
  if (o.max_modification_iterations < 0) fail("max_modification_iterations must be non-negative");
  if (o.optimiser_max_iterations < 0) fail("optimiser_max_iterations must be non-negative");
  if (!(o.min_foot_share >= 0 && o.min_foot_share < 0.5))
    fail("min_foot_share = " + num(o.min_foot_share) + " must be in [0, 0.5)");
  for (int j = 0; j < 6; ++j)
    if (!(o.sync_accel(j) > 0) || !std::isfinite(o.sync_accel(j)))
      fail("sync_accel(" + std::to_string(j) + ") = " + num(o.sync_accel(j)) + " must be positive and finite");
  if (!(o.yaw_sync_accel > 0) || !std::isfinite(o.yaw_sync_accel))
    fail("yaw_sync_accel = " + num(o.yaw_sync_accel) + " rad/s^2 must be positive and finite");
  if (!(o.sync_tolerance >= 0) || !std::isfinite(o.sync_tolerance))
    fail("sync_tolerance must be non-negative and finite");
  if (!(o.friction >= 0) || !std::isfinite(o.friction))
    fail("friction = " + num(o.friction) + " must be non-negative and finite (0: the yaw moment is not limited)");
  for (int s = 0; s < 2; ++s) {
    const auto& poly = robot.config.feet[s].sole_polygon;
    if (poly.empty()) continue;
    Vec2 lo = poly[0], hi = poly[0];
    for (const auto& v : poly) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const double width = ConvexPolygon::hull(poly.data(), static_cast<int>(poly.size())).minimumWidth();
    if (o.support_margin >= 0.5 * width - 1e-9)  // (the hull is on a 1e-9 m grid)
      fail("support_margin = " + num(o.support_margin) + " m is half the foot or more: the " +
           (s == 0 ? "right" : "left") + " sole is " + num(hi.x() - lo.x()) + " m x " + num(hi.y() - lo.y()) +
           " m (smallest width " + num(width) +
           " m): the support of that foot alone, shrunk by the margin, would collapse to a point; use a margin below " +
           num(0.5 * width) + " m");
  }
}

MracFilter::MracFilter(const Robot& robot, const FilterOptions& options)
    : robot_(robot), model_(robot.model), opt_(options), data_(robot.model), data_ref_(robot.model),
      q_(neutralConfiguration(robot.model)), v_(VecX::Zero(robot.model.nv)), fext_(robot.model.nb, Vec6::Zero()) {
  validateFilterOptions(robot, opt_);
  is_leg_.assign(model_.nj, false);
  for (int s = 0; s < 2; ++s) {
    for (int j : robot.feet[s].leg_joints) is_leg_[j] = true;
    const int n = static_cast<int>(robot.feet[s].leg_joints.size());
    J_[s].setZero(6, model_.nv);
    Jleg_[s].setZero(6, n);
    L_[s].setZero(n, 6);
    l_[s].setZero(n);
  }
  zmp_alpha_.setZero(model_.nv);
  out_.q.setZero(model_.nq);
  out_.v.setZero(model_.nv);
  out_.a.setZero(model_.nv);
  out_.tau.setZero(model_.nv);
  if (opt_.reference_torques) out_.tau_reference.setZero(model_.nv);
  reset(robot.standing_q, VecX::Zero(model_.nv));
}

MracFilter::~MracFilter() = default;

void MracFilter::reset(const Eigen::Ref<const VecX>& q0, const Eigen::Ref<const VecX>& v0) {
  detail::checkSize("MracFilter::reset", "q0", q0.size(), model_.nq);
  detail::checkSize("MracFilter::reset", "v0", v0.size(), model_.nv);
  q_ = q0;
  v_ = v0;
  lost_ = false;
  delta_.setZero();
  delta_dot_.setZero();
  preview_p_.setZero();
  preview_v_.setZero();
  preview_a_.setZero();
  forwardKinematics(model_, data_, q_);
  for (int s = 0; s < 2; ++s) {
    foot_target_[s] = framePlacement(model_, data_, robot_.feet[s].sole_frame);
    foot_twist_[s].setZero();
    foot_accel_[s].setZero();
  }
  moving_feet_ = false;
  supportRegion();
  if (general_) general_->resetWarmStart();
}

void MracFilter::setState(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v) {
  detail::checkSize("MracFilter::setState", "q", q.size(), model_.nq);
  detail::checkSize("MracFilter::setState", "v", v.size(), model_.nv);
  q_ = q;
  v_ = v;
}

void MracFilter::setTorsoPreview(const Vec3& p, const Vec3& v, const Vec3& a) {
  preview_p_ = p;
  preview_v_ = v;
  preview_a_ = a;
}

void MracFilter::setFeet(const bool stance[2], const Pose sole[2], const Vec6 twist[2], const Vec6 acceleration[2]) {
  for (int s = 0; s < 2; ++s) {
    opt_.contact[s] = stance[s];
    foot_target_[s] = sole[s];
    foot_twist_[s] = twist[s];
    foot_accel_[s] = acceleration[s];
  }
  moving_feet_ = true;
  supportRegion();
}

void MracFilter::supportRegion() {
  Vec2 pts[2 * ConvexPolygon::kMaxVertices];
  int n = 0;
  for (int s = 0; s < 2; ++s) {
    FootContact& f = feet_[s];
    f.in_contact = opt_.contact[s];
    f.sole = foot_target_[s];
    f.ankle = framePlacement(model_, data_, robot_.feet[s].ankle_frame);
    Vec2 sp[ConvexPolygon::kMaxVertices];
    int m = 0;
    for (const auto& v : robot_.config.feet[s].sole_polygon) {
      if (m >= ConvexPolygon::kMaxVertices) break;
      sp[m++] = f.sole.act(Vec3(v.x(), v.y(), 0.0)).head<2>();
    }
    f.sole_polygon = ConvexPolygon::hull(sp, m);
    if (f.in_contact)
      for (int k = 0; k < m && n < 2 * ConvexPolygon::kMaxVertices; ++k) pts[n++] = sp[k];
  }
  support_ = ConvexPolygon::hull(pts, n);
  support_shrunk_ = support_.shrunk(opt_.support_margin);
  // The stance frame: yaw of the mean sole x axis of the feet in contact (of both when none is).
  Vec3 x = Vec3::Zero();
  for (int s = 0; s < 2; ++s)
    if (feet_[s].in_contact || (!feet_[0].in_contact && !feet_[1].in_contact)) x += feet_[s].sole.R.col(0);
  stance_R_ = Eigen::AngleAxisd(std::atan2(x.y(), x.x()), Vec3::UnitZ()).toRotationMatrix();
  for (int s = 0; s < 2; ++s) {
    const Mat3& R = feet_[s].sole.R;
    foot_rect_[s] = inscribedRectangle(
        feet_[s].sole_polygon, Eigen::AngleAxisd(std::atan2(R(1, 0), R(0, 0)), Vec3::UnitZ()).toRotationMatrix());
  }
  // The ground is where the soles stand (the mean height of the soles in contact; of both when none is).
  int nc = 0;
  double z = 0;
  for (int s = 0; s < 2; ++s)
    if (feet_[s].in_contact) z += feet_[s].sole.p.z(), ++nc;
  ground_z_ = nc ? z / nc : 0.5 * (feet_[0].sole.p.z() + feet_[1].sole.p.z());
}

Vec6 MracFilter::toStance(const Vec6& w) const {
  Vec6 s;
  s.head<3>() = stance_R_.transpose() * w.head<3>();
  s.tail<3>() = stance_R_.transpose() * w.tail<3>();
  return s;
}

Vec6 MracFilter::fromStance(const Vec6& s) const {
  Vec6 w;
  w.head<3>() = stance_R_ * s.head<3>();
  w.tail<3>() = stance_R_ * s.tail<3>();
  return w;
}

// Eq. 19-20 with a fixed-foot drift correction: J_leg q̈_leg = a_des − J_base a_base − J̇ q̇, written as
// q̈_leg = L a_base + l. Needs forwardKinematics(q, v, 0) in data_.
void MracFilter::legAccelerations(VecX& alpha) {
  for (int s = 0; s < 2; ++s) {
    const auto& legs = robot_.feet[s].leg_joints;
    const VecLeg ql = L_[s] * alpha.head<6>() + l_[s];
    for (size_t k = 0; k < legs.size(); ++k) alpha(model_.jointV(legs[k])) = ql(static_cast<int>(k));
  }
}

ZmpResult MracFilter::zmpAt(const VecX& alpha) {
  zmp_alpha_ = alpha;
  return computedZmpAtKinematics(model_, data_, v_, alpha, opt_.min_normal_force, ground_z_);
}

// One control step, as its stages (style: MuJoCo's mj_forward): the reference ZMP, the
// synchronisation, the RAC command on the modified torso motion, the synchronisation kept from pushing
// the ZMP out, the modification, the force distribution, the torques, the guards, the integration.
const FilterStep& MracFilter::step(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                                   const Eigen::Ref<const VecX>& a_ref) {
  detail::checkSize("MracFilter::step", "q_ref", q_ref.size(), model_.nq);
  detail::checkSize("MracFilter::step", "v_ref", v_ref.size(), model_.nv);
  detail::checkSize("MracFilter::step", "a_ref", a_ref.size(), model_.nv);
  FilterStep& o = out_;
  o.q = q_;
  o.v = v_;
  o.legs_damped = false;
  referenceZmp(q_ref, v_ref, a_ref);
  if (lost_) {  // frozen: the output ends at the lost step; the reference's ZMP and torques go on
    o.lost = true;
    if (opt_.reference_torques) referenceTorques();
    return o;
  }
  if (!feet_[0].in_contact && !feet_[1].in_contact) {  // stepping: no foot on the ground
    o.lost = lost_ = true;
    o.lost_reason = "flight: neither foot stands on the ground (the filter balances on a support only)";
    if (opt_.reference_torques) referenceTorques();
    return o;
  }
  StepContext c;
  c.Md = torsoFromBase(basePose(q_ref), v_ref.head<6>(), a_ref.head<6>());
  c.Xc = basePose(q_);
  c.vB = v_.head<6>();
  c.cur = torsoFromBase(c.Xc, c.vB, Vec6::Zero());
  c.mode = synchronise(c.u);
  c.Mm.X = Pose(exp3(delta_.head<3>()) * c.Md.X.R, c.Md.X.p + delta_.tail<3>() + preview_p_);
  c.Mm.xd = c.Md.xd + delta_dot_;
  c.Mm.xd.tail<3>() += preview_v_;
  c.xdd_preview.tail<3>() = preview_a_;

  VecX& alpha = o.a;
  upperBodyAccelerations(q_ref, v_ref, a_ref, alpha);
  legJacobians();
  // Torso (14-16) on the modified motion.
  c.xdd_fb = robot_.config.torso_kv.cwiseProduct(c.Mm.xd - c.cur.xd) +
             robot_.config.torso_kp.cwiseProduct(torsoError(c.Xc, c.Mm.X));
  setTorsoAcceleration(c, c.u, alpha);
  ZmpResult z = zmpAt(alpha);
  if (!c.u.isZero(0.0) && z.supported && support_shrunk_.signedDistance(z.p.head<2>()) > kInsideTol)
    z = limitSynchronisation(c, alpha);
  o.sync_acceleration = c.u;
  o.zmp_commanded = z;
  o.flight = !z.supported;
  o.modification_iterations = 0;
  o.residual_paper = o.residual_exact = 0.0;
  if (z.supported && support_shrunk_.signedDistance(z.p.head<2>()) > kInsideTol) {
    c.mode = FilterMode::Modifying;
    modify(c, alpha, z);
  }
  limitYawMoment(c, alpha, z);
  o.zmp_output = z;
  o.output_distance = z.supported ? support_shrunk_.signedDistance(z.p.head<2>()) : INFINITY;
  o.mode = c.mode;

  distribute(z);
  torques(alpha);
  o.torso_desired = c.Md;
  o.torso_modified = c.Mm;
  o.torso_modified.xdd = c.Md.xdd + c.xdd_preview + c.u;
  o.delta = delta_;
  o.delta.tail<3>() += preview_p_;
  o.preview = preview_p_;
  o.support = support_;
  o.support_shrunk = support_shrunk_;
  if (guards(c)) return o;

  // Integrate Δ (semi-implicit Euler) and the robot state.
  const double dt = opt_.dt;
  delta_dot_ += c.u * dt;
  delta_ += delta_dot_ * dt;
  v_ += alpha * dt;
  integrate(model_, q_, v_, dt, q_);
  return o;
}

// Reference motion ZMP (what the IK asked for); data_ref_ keeps the reference's kinematics for its torques.
void MracFilter::referenceZmp(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                              const Eigen::Ref<const VecX>& a_ref) {
  FilterStep& o = out_;
  forwardKinematics(model_, data_ref_, q_ref);
  o.zmp_reference = computedZmpAtKinematics(model_, data_ref_, v_ref, a_ref, opt_.min_normal_force, ground_z_);
  o.reference_distance =
      o.zmp_reference.supported ? support_shrunk_.signedDistance(o.zmp_reference.p.head<2>()) : INFINITY;
}

// Synchronisation (eq. 30) while Δ ≠ 0, from when the reference ZMP is back inside the shrunk support
// (paper §V-C, §VII); until then Δ̈ = 0 unless the modification acts. Per component in the stance frame
// (x along the feet's heading, y left, z up): the result does not depend on which way the robot faces.
// Writes u (Δ̈, world) and snaps the components that arrived.
FilterMode MracFilter::synchronise(Vec6& u) {
  u.setZero();
  FilterMode mode = FilterMode::Tracking;
  const bool reference_inside = opt_.sync_start == SyncStart::Always || out_.reference_distance <= kInsideTol;
  if (!delta_.isZero(0.0) || !delta_dot_.isZero(0.0)) mode = FilterMode::Synchronising;
  if (mode == FilterMode::Synchronising && reference_inside) {
    Vec6 d_s = toStance(delta_), dd_s = toStance(delta_dot_), u_s;
    bool snapped = false;
    for (int j = 0; j < 6; ++j) {
      bool done = false;
      u_s(j) = bangBang(d_s(j), dd_s(j), syncAccel(j), opt_.dt, opt_.sync_tolerance, done);
      if (done) d_s(j) = dd_s(j) = 0.0, snapped = true;
    }
    if (snapped) {
      delta_ = fromStance(d_s);
      delta_dot_ = fromStance(dd_s);
    }
    u = fromStance(u_s);
    if (delta_.isZero(0.0) && delta_dot_.isZero(0.0)) mode = FilterMode::Tracking;
  }
  return mode;
}

double MracFilter::syncAccel(int j) const {
  return j == 2 && opt_.friction > 0 ? opt_.yaw_sync_accel : opt_.sync_accel(j);
}

// Upper body (21-23): computed-torque tracking of the reference; the base and leg entries zero.
void MracFilter::upperBodyAccelerations(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                                        const Eigen::Ref<const VecX>& a_ref, VecX& alpha) {
  const Model& m = model_;
  alpha.setZero();
  for (int j = 0; j < m.nj; ++j) {
    if (is_leg_[j]) continue;
    const int iv = m.jointV(j), iq = m.jointQ(j);
    alpha(iv) = a_ref(iv) + robot_.ub_kv(j) * (v_ref(iv) - v_(iv)) + robot_.ub_kp(j) * (q_ref(iq) - q_(iq));
  }
}

// Legs: Jacobians and bias at the current state (19-20): q̈_leg = L a_base + l per foot. From here on
// data_ holds the kinematics at q_ (crba and baseArticulatedInertia recompute the same): every ZMP and
// the torques use them.
void MracFilter::legJacobians() {
  const Model& m = model_;
  forwardKinematics(m, data_, q_, v_, data_.zero_nv);
  for (int s = 0; s < 2; ++s) {
    const int sf = robot_.feet[s].sole_frame;
    frameJacobian(m, data_, sf, J_[s]);
    const Vec6 bias = frameClassicalAcceleration(m, data_, sf);
    const Pose Xs = framePlacement(m, data_, sf);
    Vec6 a_des = opt_.foot_kp * torsoError(Xs, foot_target_[s]) - opt_.foot_kv * frameVelocity(m, data_, sf);
    // A moving target: its acceleration fed forward, and its velocity half a step back, the instant the
    // state's velocity stands for under the semi-implicit integration below (v_{k+1} = v_k + α dt,
    // q_{k+1} = q_k + v_{k+1} dt: the velocities live between the positions). With the velocity at t_k
    // the sole lags its target by ṗ dt / 2 (1.2 mm at 0.5 m/s and 200 Hz), carried into the stance.
    if (moving_feet_) a_des += foot_accel_[s] + opt_.foot_kv * (foot_twist_[s] - 0.5 * opt_.dt * foot_accel_[s]);
    const auto& legs = robot_.feet[s].leg_joints;
    const int n = static_cast<int>(legs.size());
    for (int k = 0; k < n; ++k) Jleg_[s].col(k) = J_[s].col(m.jointV(legs[k]));
    const Eigen::Matrix<double, 6, 6> Jb = J_[s].leftCols<6>();
    bool square = n == 6;
    if (square) {
      lu_[s].compute(Mat6(Jleg_[s]));
      square = lu_[s].rcond() > opt_.leg_rcond;
      out_.legs_damped |= !square;
    }
    if (square) {
      L_[s] = -lu_[s].solve(Jb);
      l_[s] = lu_[s].solve(Vec6(a_des - bias));
    } else {
      // Fewer than 6 joints, or a near-singular leg (knee straight): damped least squares.
      const double damping = n == 6 ? 1e-4 : opt_.leg_damping;
      const Mat6 A = Jleg_[s] * Jleg_[s].transpose() + damping * Mat6::Identity();
      const Eigen::LDLT<Mat6> ldlt(A);
      L_[s] = -Jleg_[s].transpose() * ldlt.solve(Jb);
      l_[s] = Jleg_[s].transpose() * ldlt.solve(Vec6(a_des - bias));
    }
  }
}

// The base acceleration for the torso command ẍ_d + u + feedback (world), and the legs' (19-20).
void MracFilter::setTorsoAcceleration(const StepContext& c, const Vec6& u, VecX& alpha) {
  alpha.head<6>() = baseAccelerationFromWorld(c.Xc, c.vB, Vec6(c.Md.xdd + c.xdd_preview + u + c.xdd_fb));
  legAccelerations(alpha);
}

// The synchronising acceleration must not push the ZMP out (§V-C): scale it down, per component of the
// stance frame, so that one component pushing the ZMP out (say, lateral) does not stop the others from
// braking (fore/aft): with the whole vector scaled, a torso still moving after a modification kept
// drifting until a leg reached its limit (CMU 13_26 in upper-body mode). f_net is affine in u:
// f(u) = f0 + Σ u_j g_j, g_j from one evaluation per component; the components are taken greedily,
// each scaled by bisection on the affine wrench (no RNEA): positions first, and with the yaw limit the
// most urgent first, the one whose stopping point |Δ_j| + Δ̇_j²/(2 ẍ_s) is nearest its guard
// (max_torso_rotation, max_torso_offset). Positions first let a torso the yaw limit set turning keep
// turning at 2 rad/s with the ZMP on the edge until the rotation guard (CMU 131_04 on the G1); without
// the limit nothing sets the yaw turning, and the paper's filter keeps its order (docs/results.md §VII
// is unchanged). Returns the ZMP at c.u.
ZmpResult MracFilter::limitSynchronisation(StepContext& c, VecX& alpha) {
  Vec6& u = c.u;
  setTorsoAcceleration(c, Vec6::Zero(), alpha);
  const ZmpResult z0 = zmpAt(alpha);
  if (z0.supported && support_shrunk_.signedDistance(z0.p.head<2>()) <= kInsideTol) {
    Vec6 u_s = toStance(u);
    Vec6 f_acc = z0.f_net;
    std::array<int, 6> order = {3, 4, 5, 0, 1, 2};
    if (opt_.friction > 0) {  // the yaw limit: most urgent first
      const Vec6 d_s = toStance(delta_), dd_s = toStance(delta_dot_);
      std::array<double, 6> urgency;
      for (int j = 0; j < 6; ++j)
        urgency[j] = (std::abs(d_s(j)) + dd_s(j) * dd_s(j) / (2.0 * syncAccel(j))) /
                     (j < 3 ? opt_.max_torso_rotation : opt_.max_torso_offset);
      // Insertion sort: stable and without allocation (std::stable_sort's buffer allocates).
      for (int a = 1; a < 6; ++a)
        for (int b = a; b > 0 && urgency[order[b]] > urgency[order[b - 1]]; --b) std::swap(order[b], order[b - 1]);
    }
    for (int j : order) {
      if (u_s(j) == 0.0) continue;
      Vec6 e_s = Vec6::Zero();
      e_s(j) = u_s(j);
      setTorsoAcceleration(c, fromStance(e_s), alpha);
      const Vec6 g = zmpAt(alpha).f_net - z0.f_net;
      auto inside = [&](double sc) {
        const ZmpResult zm = zmpOfWrench(f_acc + sc * g, opt_.min_normal_force, ground_z_);
        return zm.supported && support_shrunk_.signedDistance(zm.p.head<2>()) <= 0.0;
      };
      double lo = 0.0, hi = 1.0;
      if (inside(1.0)) {
        lo = 1.0;
      } else {
        for (int it = 0; it < 20; ++it) {
          const double mid = 0.5 * (lo + hi);
          (inside(mid) ? lo : hi) = mid;
        }
      }
      u_s(j) *= lo;
      f_acc += lo * g;
    }
    u = fromStance(u_s);
  } else {
    u.setZero();
  }
  setTorsoAcceleration(c, u, alpha);
  return zmpAt(alpha);
}

// Acceleration modification (§V-B, 24-29) while the commanded ZMP is outside the shrunk support: the
// net wrench with its ZMP projected, the torso acceleration that gives it (exact map or the paper's
// eq. 27), iterated; c.u collects Δẍ. Writes z (the output ZMP) and the residual statistics.
void MracFilter::modificationMaps(StepContext& c) {
  if (c.maps) return;
  const Model& m = model_;
  // World ← base force transform (f_net = T f_t) and, for the exact map, G = T (M_bb + Σ M_b,leg L).
  const Mat6 T = data_.Xup[0].matrix().transpose();
  crba(m, data_, q_);
  Mat6 Mb = data_.M.topLeftCorner<6, 6>();
  for (int s = 0; s < 2; ++s) {
    const auto& legs = robot_.feet[s].leg_joints;
    for (size_t k = 0; k < legs.size(); ++k) Mb += data_.M.block<6, 1>(0, m.jointV(legs[k])) * L_[s].row(k);
  }
  c.Glu.compute(T * Mb);
  c.IAldlt.compute(baseArticulatedInertia(m, data_, q_));
  c.maps = true;
}

// Δa_t for a net wrench change ΔF (world, about the origin): the exact map or the paper's (26, 27).
Vec6 MracFilter::baseAccelerationFor(StepContext& c, const Vec6& dF) {
  modificationMaps(c);
  return opt_.modification == ModificationMode::Paper ? Vec6(c.IAldlt.solve(data_.Xup[0].applyForce(dF)))
                                                      : Vec6(c.Glu.solve(dF));
}

void MracFilter::modify(StepContext& c, VecX& alpha, ZmpResult& z) {
  FilterStep& o = out_;
  modificationMaps(c);
  for (int it = 0; it < opt_.max_modification_iterations; ++it) {
    const Vec3 p_m3 = [&] {
      const Vec2 pm = support_shrunk_.project(z.p.head<2>());
      return Vec3(pm.x(), pm.y(), ground_z_);
    }();
    const Vec6 dF = modifiedNetWrench(z.f_net, z.p, p_m3, c.Xc.p) - z.f_net;  // (24, 25), world
    const Vec6 da_paper = c.IAldlt.solve(data_.Xup[0].applyForce(dF));  // (26, 27)
    const Vec6 da_exact = c.Glu.solve(dF);
    if (it == 0) {
      // Residual ZMP error of each mode, one step from the same command.
      for (int k = 0; k < 2; ++k) {
        VecX& trial = o.v;  // scratch of size nv (restored below)
        trial = alpha;
        trial.head<6>() += k == 0 ? da_paper : da_exact;
        legAccelerations(trial);
        const ZmpResult zt = zmpAt(trial);
        (k == 0 ? o.residual_paper : o.residual_exact) = (zt.p - p_m3).norm();
      }
      o.v = v_;
    }
    const Vec6 da = opt_.modification == ModificationMode::Paper ? da_paper : da_exact;
    alpha.head<6>() += da;
    legAccelerations(alpha);
    c.u.head<3>() += c.Xc.R * da.head<3>();  // (28, 29): Δẍ = blockdiag(R, R) Δa
    c.u.tail<3>() += c.Xc.R * da.tail<3>();
    ++o.modification_iterations;
    z = zmpAt(alpha);
    if (!z.supported || support_shrunk_.signedDistance(z.p.head<2>()) <= kInsideTol) break;
  }
}

// Beyond the paper (yaw_friction.hpp): the ground wrench's vertical moment about the ZMP brought into
// what friction lets the two feet carry there (each foot its own rectangle, loaded as the geometric split
// loads it: twoFootYawInterval), by a pure couple Δf_t = [Δn_z e_z; 0]: the net force and the ZMP stay
// (exactly with the exact map, and with them the split's loads), the torso's angular acceleration (mostly
// its yaw) takes the change, and the synchronisation brings the torso back afterwards. Nothing when no
// moment can be carried (a foot ZMP beyond its rectangle, or the tangential force beyond friction: the
// report's friction use). distribute() then shares the moment between the feet (assignYawMoment).
void MracFilter::limitYawMoment(StepContext& c, VecX& alpha, ZmpResult& z) {
  FilterStep& o = out_;
  o.yaw_limited = false;
  o.yaw_moment = 0.0;
  o.yaw_interval = YawInterval();
  if (!(opt_.friction > 0) || !z.supported) return;
  const double n_z = verticalMomentAbout(z.f_net, z.p);
  for (int s = 0; s < 2; ++s) feet_[s].ankle = framePlacement(model_, data_, robot_.feet[s].ankle_frame);
  distributeGeometric(z.f_net, z.p, feet_, yaw_split_);
  const double fz[2] = {yaw_split_.foot[0].force.z(), yaw_split_.foot[1].force.z()};
  const Vec3 zmp[2] = {yaw_split_.foot[0].zmp, yaw_split_.foot[1].zmp};
  const TwoFootYaw T =
      twoFootYawInterval(foot_rect_, fz, zmp, z.f_net.segment<2>(3), z.p, pyramidFriction(opt_.friction));
  const YawInterval I{T.lo, T.hi, T.carried};
  o.yaw_moment = n_z;
  o.yaw_interval = I;
  if (!I.carried) return;
  const double target = std::clamp(n_z, I.lo, I.hi);
  if (std::abs(target - n_z) <= 1e-9 * (1.0 + std::abs(n_z))) return;
  Vec6 dF = Vec6::Zero();
  dF(2) = target - n_z;
  const Vec6 da = baseAccelerationFor(c, dF);
  alpha.head<6>() += da;
  legAccelerations(alpha);
  c.u.head<3>() += c.Xc.R * da.head<3>();
  c.u.tail<3>() += c.Xc.R * da.tail<3>();
  c.mode = FilterMode::Modifying;
  o.yaw_limited = true;
  z = zmpAt(alpha);
  o.yaw_moment = verticalMomentAbout(z.f_net, z.p);
}

// Force distribution (31-41): geometric, or the general (Ipopt) split when asked or, in auto, when the
// feet are not side by side and the geometric one had to clamp.
void MracFilter::distribute(const ZmpResult& z) {
  FilterStep& o = out_;
  for (int s = 0; s < 2; ++s) feet_[s].ankle = framePlacement(model_, data_, robot_.feet[s].ankle_frame);
  if (!z.supported) {
    o.distribution = Distribution();
    return;
  }
  const bool both = feet_[0].in_contact && feet_[1].in_contact;
  bool optimise = both && opt_.distribution == DistributionMode::Optimised;
  if (!optimise) {
    distributeGeometric(z.f_net, z.p, feet_, o.distribution);
    // Auto, feet not side by side (toed out, staggered): the geometric split where it is exact (each
    // foot ZMP on its sole where the equations put it), the general one where it had to clamp.
    optimise = both && opt_.distribution == DistributionMode::Auto &&
               (o.distribution.status == DistributionStatus::GeometricClamped || opt_.optimise_staggered) &&
               !feetSideBySide(feet_);
  }
  if (optimise) {
    if (!general_) {  // on first use
      GeneralDistributor::Options go;
      go.max_iterations = opt_.optimiser_max_iterations;
      general_ = std::make_unique<GeneralDistributor>(go);
    }
    if (!general_->solve(z.f_net, z.p, feet_, o.distribution)) {
      distributeGeometric(z.f_net, z.p, feet_, o.distribution);
      o.distribution.status = DistributionStatus::OptimiserFailed;
    }
  }
  if (both) keepMinimumShare(z.f_net, z.p, feet_, opt_.min_foot_share, o.distribution);
  o.distribution.yaw_assigned = false;
  if (opt_.friction > 0 && both)
    assignYawMoment(z.f_net, z.p, foot_rect_, pyramidFriction(opt_.friction), feet_, o.distribution);
}

// Torques: τ = ID(q, q̇, α, f_R, f_L) = ID(q, q̇, α) − Σ J_footᵀ w_foot, the free-space part from the last
// ZMP evaluation when it was at α; the reference's with its own geometric split on the same feet.
void MracFilter::torques(const VecX& alpha) {
  const Model& m = model_;
  FilterStep& o = out_;
  for (auto& f : fext_) f.setZero();
  for (int s = 0; s < 2; ++s) fext_[robot_.feet[s].body] += o.distribution.foot[s].wrench_world();
  if (zmp_alpha_ != alpha) rneaAtKinematics(m, data_, v_, alpha);
  addExternalForces(m, data_, fext_);
  o.tau = data_.tau;
  o.f_t_norm = o.tau.head<6>().norm();
  if (opt_.reference_torques) referenceTorques();
}

// The reference's torques, its net ground wrench split geometrically on the fixed feet (clamped to the
// soles when its ZMP is outside); data_ref_ holds its free-space torques (referenceZmp).
void MracFilter::referenceTorques() {
  const Model& m = model_;
  FilterStep& o = out_;
  const ZmpResult& zr = o.zmp_reference;  // the feet are fixed: the reference's contacts are feet_
  if (zr.supported)
    distributeGeometric(zr.f_net, zr.p, feet_, reference_distribution_);
  else
    reference_distribution_ = Distribution();
  for (auto& f : fext_) f.setZero();
  for (int s = 0; s < 2; ++s) fext_[robot_.feet[s].body] += reference_distribution_.foot[s].wrench_world();
  addExternalForces(m, data_ref_, fext_);  // data_ref_.tau: the reference ZMP's free-space torques
  o.tau_reference = data_ref_.tau;
}

// Guards: stop rather than diverge when the torso would have to go beyond what can be balanced. True
// when this step is lost (the state is not integrated).
bool MracFilter::guards(const StepContext& c) {
  FilterStep& o = out_;
  const double track_err = (c.Xc.p - c.Mm.X.p).norm();
  o.lost = false;
  o.lost_reason = "";
  if (!o.a.allFinite() || !o.tau.allFinite())
    o.lost_reason = "non-finite accelerations or torques";
  else if ((delta_.tail<3>() + preview_p_).norm() > opt_.max_torso_offset)
    o.lost_reason = "torso modification beyond the offset limit";
  else if (delta_.head<3>().norm() > opt_.max_torso_rotation)
    o.lost_reason = "torso modification beyond the rotation limit";
  else if (track_err > opt_.max_tracking_error)
    o.lost_reason = "the torso could not follow the modified motion";
  else
    for (int s = 0; s < 2 && !*o.lost_reason; ++s)
      for (int j : robot_.feet[s].leg_joints)
        if (model_.bounded[j] &&
            (q_(model_.jointQ(j)) < model_.lower[j] - 1e-9 || q_(model_.jointQ(j)) > model_.upper[j] + 1e-9)) {
          o.lost_reason =
              "a leg joint reached its position limit: the legs cannot carry the torso where balance needs it";
          break;
        }
  if (!*o.lost_reason) return false;
  o.lost = lost_ = true;
  return true;
}

}  // namespace mrac
