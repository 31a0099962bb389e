#include "mrac/ik/cclik.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mrac/com.hpp"
#include "mrac/configuration.hpp"
#include "mrac/ik/collision_constraint.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::ik {

namespace {
[[noreturn]] void bad(const std::string& field, const std::string& what) {
  throw std::invalid_argument("IkOptions." + field + ": " + what);
}
void nonNegative(const TaskWeight& w, const char* name) {
  if (!(w.position >= 0) || !(w.orientation >= 0)) bad(name, "weights must be non-negative");
}
constexpr double kInf = std::numeric_limits<double>::infinity();
// The damper stops this far outside the configured margin, so that linearisation and the output
// smoothing keep the clearance above the margin itself (m).
constexpr double kCollisionBuffer = 0.003;
}  // namespace

void IkOptions::validate() const {
  if (!(rate > 0) || !std::isfinite(rate)) bad("rate", "must be positive, got " + std::to_string(rate));
  nonNegative(hand, "hand");
  nonNegative(elbow, "elbow");
  nonNegative(shoulder, "shoulder");
  nonNegative(head, "head");
  nonNegative(chest, "chest");
  if (!(posture_weight >= 0)) bad("posture_weight", "must be non-negative");
  if (!(damping >= 0)) bad("damping", "must be non-negative");
  if (!(gain >= 0)) bad("gain", "must be non-negative");
  if (!(max_feedback_speed > 0) || !(max_feedback_rate > 0)) bad("max_feedback_*", "must be positive");
  if (max_iters < 1) bad("max_iters", "must be at least 1");
  if (!(velocity_scale > 0 && velocity_scale <= 1)) bad("velocity_scale", "must be in (0, 1]");
  if (!(limit_security >= 0)) bad("limit_security", "must be non-negative");
  if (!(limit_gain > 0)) bad("limit_gain", "must be positive");
  if (!(max_acceleration > 0)) bad("max_acceleration", "must be positive");
  if (!(collision_margin >= 0)) bad("collision_margin", "must be non-negative");
  if (!(collision_influence > collision_margin)) bad("collision_influence", "must exceed collision_margin");
  if (!(collision_deceleration > 0)) bad("collision_deceleration", "must be positive");
  if (!(torso_gain > 0) || !(torso_max_acceleration > 0) || !(torso_max_angular_acceleration > 0))
    bad("torso_*", "gain and accelerations must be positive");
  if (!(torso.knee_margin >= 0)) bad("torso.knee_margin", "must be non-negative");
  if (!(torso.max_tilt > 0 && torso.max_tilt < 1.5)) bad("torso.max_tilt", "must be in (0, 1.5) rad");
  if (!(torso.max_yaw > 0 && torso.max_yaw < 3.0)) bad("torso.max_yaw", "must be in (0, 3) rad");
  if (!(torso.position_softness > 0 && torso.height_softness > 0 && torso.angle_softness > 0))
    bad("torso.*_softness", "must be positive");
  if (!(com_gain >= 0) || !std::isfinite(com_gain)) bad("com_gain", "must be non-negative");
  if (!(lead_in >= 0)) bad("lead_in", "must be non-negative");
  if (!(lead_out >= 0)) bad("lead_out", "must be non-negative");
  if (!(lead_in_ramp >= 0 && lead_in_ramp <= 60)) bad("lead_in_ramp", "must be in [0, 60] s");
  if (!(return_speed > 0 && return_speed < 1e3)) bad("return_speed", "must be positive");
  if (!(return_angular_speed > 0 && return_angular_speed < 1e3)) bad("return_angular_speed", "must be positive");
  if (!(hold >= 0 && hold <= 60)) bad("hold", "must be in [0, 60] s");
  if (!(landmark_smoothing >= 0)) bad("landmark_smoothing", "must be non-negative");
  if (!(smoothing_width >= 0)) bad("smoothing_width", "must be non-negative");
  if (smoothing_degree < 3 || smoothing_degree > 7) bad("smoothing_degree", "must be in [3, 7]");
  if (!(converged_tolerance > 0)) bad("converged_tolerance", "must be positive");
}

Cclik::Cclik(const Robot& robot, const IkOptions& options)
    : robot_(robot), opt_((options.validate(), options)), dt_(1.0 / options.rate), data_(robot.model),
      ds_(robot, robot.standing_q), torso_(ds_, options.torso), data_com_(robot.model), qp_base_(6, 1), qp_(1, 1) {
  const Model& m = robot.model;
  // Upper body = every actuated joint that is not a leg joint.
  std::vector<char> is_leg(m.nj, 0);
  for (int s = 0; s < 2; ++s)
    for (int j : ds_.leg(s).joints) is_leg[j] = 1;
  col_of_body_.assign(m.nb, -1);
  for (int j = 0; j < m.nj; ++j) {
    if (is_leg[j]) continue;
    col_of_body_[m.bodyOfJoint(j)] = static_cast<int>(ub_joints_.size());
    ub_joints_.push_back(j);
    lower_.push_back(m.bounded[j] ? m.lower[j] : -kInf);
    upper_.push_back(m.bounded[j] ? m.upper[j] : kInf);
    vmax_.push_back(robot.velocity_bound[j]);
  }
  n_u_ = static_cast<int>(ub_joints_.size());
  locked_.assign(static_cast<size_t>(n_u_), 0);
  for (int c = 0; c < n_u_; ++c)
    locked_[static_cast<size_t>(c)] = static_cast<size_t>(ub_joints_[c]) < robot.ik_locked.size() &&
                                      robot.ik_locked[static_cast<size_t>(ub_joints_[c])];
  q_rest_.resize(n_u_);
  for (int c = 0; c < n_u_; ++c) q_rest_(c) = robot.standing_q(m.jointQ(ub_joints_[c]));

  // Tasks: the landmarks with a task frame moved by the upper body.
  const struct {
    Landmark l;
    TaskWeight w;
  } wanted[] = {{Landmark::Chest, opt_.chest},  {Landmark::Head, opt_.head},  {Landmark::RShoulder, opt_.shoulder},
                {Landmark::RElbow, opt_.elbow}, {Landmark::RHand, opt_.hand}, {Landmark::LShoulder, opt_.shoulder},
                {Landmark::LElbow, opt_.elbow}, {Landmark::LHand, opt_.hand}};
  for (const auto& t : wanted) {
    const int id = robot.taskFrame(landmarkName(t.l));
    if (id < 0 || (t.w.position <= 0 && t.w.orientation <= 0)) continue;
    const Frame& f = m.frames[id];
    bool moved = false;
    for (int b = f.body; b > 0; b = m.parent[b]) moved |= col_of_body_[b] >= 0;
    if (!moved) continue;
    Task task;
    task.landmark = static_cast<int>(t.l);
    task.body = f.body;
    task.placement = f.placement;
    task.w_pos = t.w.position;
    task.w_rot = t.w.orientation;
    tasks_.push_back(task);
  }
  const int pelvis = robot.taskFrame("pelvis");
  if (pelvis >= 0) {
    if (m.frames[pelvis].body != 0)
      throw ConfigError(robot.config.source + ": task_frames.pelvis: frame '" + m.frames[pelvis].name +
                        "' is not fixed to the base link '" + m.body_name[0] + "'");
    X_B_pelvis_inv_ = m.frames[pelvis].placement.inverse();
  }

  const int nt = static_cast<int>(tasks_.size());
  pd_.assign(nt, Vec3::Zero());
  pd_prev_ = pd_;
  carry_p_ = pd_;
  carry_r_ = pd_;
  Rd_.assign(nt, Mat3::Identity());
  Rd_prev_ = Rd_;
  tvalid_.assign(nt, 0);
  tvalid_prev_ = tvalid_;
  Jt_ = MatX::Zero(6 * nt, n_u_);
  et_ = VecX::Zero(6 * nt);
  H_ = MatX::Zero(n_u_, n_u_);
  g_ = lb_ = ub_ = dq_ = dq_total_ = dq_last_ = box_lo_ = box_hi_ = acc_lo_ = acc_hi_ = VecX::Zero(n_u_);
  const int np = std::max<int>(1, static_cast<int>(robot.capsule_pairs.size()));
  C_ = MatX::Zero(np, n_u_);
  d_ = VecX::Zero(np);
  row_pair_.assign(np, -1);
  qp_ = BoxInequalityQp(n_u_, np);
  for (int k = 0; k < static_cast<int>(robot.capsule_pairs.size()); ++k) {
    bool moved = false;
    for (int c : {robot.capsule_pairs[k].first, robot.capsule_pairs[k].second})
      for (int b = robot.capsules[c].body; b > 0; b = m.parent[b]) moved |= col_of_body_[b] >= 0;
    if (!moved) lower_pairs_.push_back(k);
  }
  lower_floor_.assign(lower_pairs_.size(), opt_.collision_margin);
  for (const ResolvedCapsule& c : robot.capsules) {
    sphere_local_.push_back(0.5 * (c.p0_B + c.p1_B));
    sphere_radius_.push_back(0.5 * (c.p1_B - c.p0_B).norm() + c.radius);
  }
  sphere_center_.assign(robot.capsules.size(), Vec3::Zero());
  leg_col_of_body_.assign(m.nb, -1);
  int nl = 0;
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < ds_.leg(s).dof(); ++k) leg_col_of_body_[ds_.leg(s).bodies[k]] = nl++;
  L_ = MatX::Zero(nl, 6);
  leg_rates_ = VecX::Zero(nl);
  Gl_ = Eigen::RowVectorXd::Zero(nl);
  const int nlow = std::max<int>(1, static_cast<int>(lower_pairs_.size()) + 3 * nl);
  Cb_ = MatX::Zero(nlow, 6);
  db_ = VecX::Zero(nlow);
  qp_base_ = BoxInequalityQp(6, nlow);
  base_lo_ = VecX::Constant(6, -kInf);
  base_hi_ = VecX::Constant(6, kInf);
  reset(robot.standing_q);
}

void Cclik::reset(const Eigen::Ref<const VecX>& q0) {
  const Model& m = robot_.model;
  if (q0.size() != m.nq)
    throw std::invalid_argument("Cclik::reset: expected q of size " + std::to_string(m.nq) + ", got " +
                                std::to_string(q0.size()));
  q_ = q0;
  q_prev_ = q0;
  q_local_ = q0;
  ds_.setFeet(q0);
  torso_.updateFeetFrame();
  X_T_ = basePose(q0);
  X_C_prev_ = X_T_;
  com_target_ = centerOfMass(m, data_com_, q0);
  com_shift_.setZero();
  torso_v_.setZero();
  torso_w_.setZero();
  has_targets_ = false;
  dq_last_.setZero();
  forwardKinematics(m, data_, q0);
  for (size_t i = 0; i < lower_pairs_.size(); ++i)
    lower_floor_[i] = std::min(opt_.collision_margin + kCollisionBuffer,
                               capsulePairClearance(robot_, data_, lower_pairs_[i]).clearance);
  status_ = IkFrameStatus();
}

const VecX& Cclik::step(const LandmarkFrame& f) {
  const int P = static_cast<int>(Landmark::Pelvis);
  if (f.valid[P]) X_T_ = Pose(f.R[P], f.p[P]) * X_B_pelvis_inv_;
  if (opt_.com_gain > 0) {
    const Vec3& c = centerOfMass(robot_.model, data_com_, q_);
    com_shift_.head<2>() += opt_.com_gain * dt_ * (com_target_ - c).head<2>();
    const Mat3& RF = torso_.feetFrame().R;
    Vec3 d = RF.transpose() * com_shift_;
    d.x() = std::clamp(d.x(), -opt_.torso.max_forward, opt_.torso.max_forward);
    d.y() = std::clamp(d.y(), -opt_.torso.max_lateral, opt_.torso.max_lateral);
    d.z() = 0;
    com_shift_ = RF * d;
    X_T_.p += com_shift_;
  }
  status_ = IkFrameStatus();
  torsoStep();
  upperBodyStep(f);
  has_targets_ = true;
  return q_;
}

// --- Torso and legs -------------------------------------------------------------------------------

double Cclik::collisionBrake(double d) const {
  // Allowed approach in one step (negative d: the required separation, capped at 1 cm a step).
  const double a = opt_.collision_deceleration * dt_ * dt_;
  if (d <= 0) return std::max(d, -0.01);
  return a * (std::sqrt(0.25 + 2 * d / a) - 0.5);
}

bool Cclik::torsoClearanceStep(const Pose& X_C, Vec6& delta) {
  const Pose X0 = basePose(q_prev_);
  delta = log6(X0.inverse() * X_C);
  int rows = 0;
  bool have_L = false;
  auto needL = [&]() {
    if (!have_L) ds_.legRateMatrix(q_prev_, L_);
    have_L = true;
  };
  // Leg-only capsule pairs within the influence distance.
  if (!lower_pairs_.empty()) {
    forwardKinematics(robot_.model, data_, q_prev_);
    for (size_t i = 0; i < lower_pairs_.size(); ++i) {
      const CapsuleDistance cd = capsulePairGradient(robot_, data_, lower_pairs_[i], leg_col_of_body_, Gl_);
      if (cd.clearance >= opt_.collision_influence) continue;
      needL();
      Cb_.row(rows).noalias() = Gl_ * L_;
      db_(rows) = -collisionBrake(cd.clearance - lower_floor_[i]);
      ++rows;
    }
  }
  // Knee and leg-limit margins within a band: c(q) ≥ 0 braked like the joint limits, c_i = s_i q_j − o_i.
  const TorsoLimits& T = opt_.torso;
  const double acc = opt_.max_acceleration * dt_ * dt_;
  auto brake = [acc](double d) { return d <= 0 ? std::max(d, -0.01) : acc * (std::sqrt(0.25 + 2 * d / acc) - 0.5); };
  constexpr double kBand = 0.15;  // rad: margins farther than this are left to the clamp
  int col = 0;
  for (int side = 0; side < 2; ++side) {
    const LegChain& leg = ds_.leg(side);
    for (int k = 0; k < leg.dof(); ++k, ++col) {
      const double qk = q_prev_(leg.q_index[k]);
      const double c[3] = {qk - leg.lower[k] - T.leg_limit_margin, leg.upper[k] - qk - T.leg_limit_margin,
                           k == leg.knee ? leg.knee_sign * qk - T.knee_margin : 1e9};
      const double sgn[3] = {1.0, -1.0, leg.knee_sign};
      for (int i = 0; i < 3; ++i) {
        if (c[i] >= kBand || rows >= Cb_.rows()) continue;
        needL();
        Cb_.row(rows) = sgn[i] * L_.row(col);
        db_(rows) = -brake(c[i]);
        ++rows;
      }
    }
  }
  if (rows == 0) return false;
  bool ok = true;
  for (int r = 0; r < rows; ++r) ok &= Cb_.row(r).dot(delta) >= db_(r);
  if (ok) return false;
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();
  W.diagonal() << 0.04, 0.04, 0.04, 1, 1, 1;  // 1 rad weighs like 0.2 m
  const Vec6 g = -(W * delta);
  Vec6 x;
  if (qp_base_.solve(W, g, base_lo_, base_hi_, Cb_, db_, rows, x) == QpStatus::Optimal) {
    delta = x;
  } else {
    delta.setZero();  // no admissible base motion: hold the base
  }
  return true;
}

Pose Cclik::torsoFollow(const TorsoClampResult& c) {
  const Pose Xk = basePose(q_prev_);
  const Vec3 vC = (c.X.p - X_C_prev_.p) / dt_, wC = log3(c.X.R * X_C_prev_.R.transpose()) / dt_;
  X_C_prev_ = c.X;
  const Vec3 ep = c.X.p - Xk.p, er = log3(c.X.R * Xk.R.transpose());
  // Leg joint rates per unit base twist: the legs' acceleration bound caps the base's.
  ds_.legRateMatrix(q_prev_, L_);
  const Mat3& R = Xk.R;
  const Vec3 up = torso_.feetFrame().R.col(2);
  Vec6 e_up = Vec6::Zero();
  e_up.tail<3>() = R.transpose() * up;
  leg_rates_.noalias() = L_ * e_up;
  const double legs_per_z = std::max(1e-6, leg_rates_.cwiseAbs().maxCoeff());  // rad per m of height
  const double A = std::min(opt_.torso_max_acceleration, opt_.max_acceleration / legs_per_z);
  const double Aw = opt_.torso_max_angular_acceleration;
  auto pursue = [&](double e, double vt, double v, double a) {
    const double brake = std::sqrt(2 * a * std::abs(e));
    const double vd = vt + std::max(-brake, std::min(brake, opt_.torso_gain * e));
    return v + std::max(-a * dt_, std::min(a * dt_, vd - v));
  };
  Vec3 v, w;
  for (int i = 0; i < 3; ++i) {
    v(i) = pursue(ep(i), vC(i), torso_v_(i), A);
    w(i) = pursue(er(i), wC(i), torso_w_(i), Aw);
  }
  // The change of the base twist, scaled so that no leg joint's rate changes by more than ā Δt.
  Vec6 dv;
  dv.head<3>() = R.transpose() * (w - torso_w_);
  dv.tail<3>() = R.transpose() * (v - torso_v_);
  leg_rates_.noalias() = L_ * dv;
  const double dq = leg_rates_.cwiseAbs().maxCoeff();
  if (dq > opt_.max_acceleration * dt_) {
    const double s = opt_.max_acceleration * dt_ / dq;
    v = torso_v_ + s * (v - torso_v_);
    w = torso_w_ + s * (w - torso_w_);
  }
  // Brake before the legs' reach (heights in the feet frame; its z is the world's).
  const double z = (Xk.p - torso_.feetFrame().p).dot(up);
  double vz = v.dot(up);
  if (std::isfinite(c.z_hi)) vz = std::min(vz, std::sqrt(2 * A * std::max(0.0, c.z_hi - z)));
  if (std::isfinite(c.z_lo)) vz = std::max(vz, -std::sqrt(2 * A * std::max(0.0, z - c.z_lo)));
  v += (vz - v.dot(up)) * up;
  return Pose(exp3(w * dt_) * Xk.R, Xk.p + v * dt_);
}

void Cclik::torsoStep() {
  q_prev_ = q_;
  const TorsoClampResult c = torso_.clamp(X_T_, q_);
  status_.torso_orientation_limited = c.orientation_limited;
  status_.torso_position_limited = c.position_limited;
  status_.torso_height_limited = c.height_limited;
  DoubleSupportResult legs = c.legs;
  auto legRatio = [&]() {
    double r = 0;
    for (int s = 0; s < 2; ++s) {
      const LegChain& leg = ds_.leg(s);
      for (int k = 0; k < leg.dof(); ++k) {
        const int i = leg.q_index[k];
        r = std::max(r, std::abs(q_(i) - q_prev_(i)) / (opt_.velocity_scale * leg.velocity_limit[k] * dt_));
      }
    }
    return r;
  };
  const Pose X0 = basePose(q_prev_);
  const Pose Xf = torsoFollow(c);
  Vec6 xi;
  if (torsoClearanceStep(Xf, xi)) status_.torso_clearance_limited = true;
  q_ = q_prev_;
  legs = ds_.solve(X0 * exp6(xi), q_);
  const double ratio = legRatio();
  // Second-order effects can still bring a lower pair under its floor (first-order dampers do not
  // see a distance that is quadratic in the base motion): check, and shorten the step.
  const double floor_tol = -1e-4 * opt_.collision_margin;
  // Knee and leg-limit margins: kept (to 0.5 mrad), or if already lost, not lost further.
  const double leg_slack0 = std::min(torso_.slack(q_prev_), -5e-4);
  const bool clear = lowerClearanceSlack(q_) >= floor_tol && torso_.slack(q_) >= leg_slack0;
  if (!legs.feet_exact || ratio > 1.0 || !clear) {
    double s = legs.feet_exact && clear ? 0.98 / ratio : 0.5;
    bool ok = false;
    for (int it = 0; it < 12 && !ok; ++it) {
      q_ = q_prev_;
      legs = ds_.solve(X0 * exp6(s * xi), q_);
      const double r = legRatio();
      const bool cl = !legs.feet_exact || (lowerClearanceSlack(q_) >= floor_tol && torso_.slack(q_) >= leg_slack0);
      if (legs.feet_exact && r <= 1.0 && cl)
        ok = true;
      else if (!legs.feet_exact || !cl)
        s *= 0.5;
      else
        s *= 0.98 / r;
    }
    if (ok) {
      status_.torso_rate_limited = ratio > 1.0;
      status_.torso_clearance_limited |= !clear;
      status_.legs_unreachable = !c.legs.feet_exact;
    } else {
      q_ = q_prev_;  // hold the base and the legs
      status_.torso_held = true;
      status_.legs_unreachable = !legs.feet_exact;
      ds_.soleErrors(q_, legs.foot_position_error, legs.foot_rotation_error);
    }
  }
  status_.foot_position_error = legs.foot_position_error;
  status_.foot_rotation_error = legs.foot_rotation_error;
  // The follower's rate is what the base actually did.
  const Pose X1 = basePose(q_);
  torso_v_ = (X1.p - X0.p) / dt_;
  torso_w_ = log3(X1.R * X0.R.transpose()) / dt_;
}

// --- Upper body -----------------------------------------------------------------------------------

void Cclik::taskErrors(bool first_iteration) {
  const Model& m = robot_.model;
  const double alpha = std::min(1.0, opt_.gain * dt_);
  int row = 0;
  for (size_t t = 0; t < tasks_.size(); ++t) {
    const Task& task = tasks_[t];
    if (!tvalid_[t]) continue;
    const Pose X = data_.oMi[task.body] * task.placement;
    const Vec3 ep = pd_[t] - X.p;
    const Vec3 er = log3(Rd_[t] * X.R.transpose());
    if (first_iteration) {
      // e = feed-forward (x_d(k+1) − x_d(k)) + feedback α (x_d(k) − x(q_k)), the feedback saturated;
      // carry = what the first-iteration error has beyond that, kept for the next iterations.
      const bool prev = has_targets_ && tvalid_prev_[t];
      Vec3 fbp = alpha * (prev ? Vec3(pd_prev_[t] - X.p) : ep);
      Vec3 fbr = alpha * (prev ? log3(Rd_prev_[t] * X.R.transpose()) : er);
      const Vec3 ffp = prev ? Vec3(pd_[t] - pd_prev_[t]) : Vec3::Zero();
      const Vec3 ffr = prev ? log3(Rd_[t] * Rd_prev_[t].transpose()) : Vec3::Zero();
      const double maxp = opt_.max_feedback_speed * dt_, maxr = opt_.max_feedback_rate * dt_;
      if (fbp.norm() > maxp) fbp *= maxp / fbp.norm();
      if (fbr.norm() > maxr) fbr *= maxr / fbr.norm();
      carry_p_[t] = ep - ffp - fbp;
      carry_r_[t] = er - ffr - fbr;
    }
    const double sp = std::sqrt(task.w_pos), sr = std::sqrt(task.w_rot);
    const bool use_p = task.w_pos > 0, use_r = task.w_rot > 0;
    if (use_p) {
      et_.segment<3>(row) = sp * (ep - carry_p_[t]);
      Jt_.middleRows<3>(row).setZero();
    }
    const int rrow = row + (use_p ? 3 : 0);
    if (use_r) {
      et_.segment<3>(rrow) = sr * (er - carry_r_[t]);
      Jt_.middleRows<3>(rrow).setZero();
    }
    for (int b = task.body; b > 0; b = m.parent[b]) {
      const int c = col_of_body_[b];
      if (c < 0) continue;
      const Vec3 z = data_.oMi[b].R.col(2);
      const bool prismatic = m.joint_type[b] == JointType::Prismatic;
      if (use_p) Jt_.block<3, 1>(row, c) = sp * (prismatic ? z : Vec3(z.cross(X.p - data_.oMi[b].p)));
      if (use_r) Jt_.block<3, 1>(rrow, c) = prismatic ? Vec3::Zero() : Vec3(sr * z);
    }
    row = rrow + (use_r ? 3 : 0);
  }
  // Unused rows stay zero.
  for (int r = row; r < Jt_.rows(); ++r) {
    Jt_.row(r).setZero();
    et_(r) = 0;
  }
}

void Cclik::updateCapsuleSpheres() {
  for (size_t c = 0; c < robot_.capsules.size(); ++c)
    sphere_center_[c] = data_.oMi[robot_.capsules[c].body].act(sphere_local_[c]);
}

double Cclik::sphereBound(int pair) const {
  const int a = robot_.capsule_pairs[pair].first, b = robot_.capsule_pairs[pair].second;
  return (sphere_center_[a] - sphere_center_[b]).norm() - sphere_radius_[a] - sphere_radius_[b];
}

int Cclik::buildCollisionRows() {
  const double ds = opt_.collision_margin + kCollisionBuffer, di = opt_.collision_influence;
  int rows = 0;
  double dmin = kInf;
  updateCapsuleSpheres();
  for (int k = 0; k < static_cast<int>(robot_.capsule_pairs.size()); ++k) {
    const double bound = sphereBound(k);  // ≤ the clearance
    if (bound >= di) {
      dmin = std::min(dmin, bound);
      continue;
    }
    const CapsuleDistance cd = capsulePairGradient(robot_, data_, k, col_of_body_, C_.row(rows));
    dmin = std::min(dmin, cd.clearance);
    if (!opt_.collision_avoidance || cd.clearance >= di) continue;
    if (C_.row(rows).squaredNorm() < 1e-18) continue;  // no upper-body joint moves this pair
    d_(rows) = -collisionBrake(cd.clearance - ds);
    row_pair_[rows] = k;
    ++rows;
  }
  status_.min_capsule_distance = dmin;
  return rows;
}

double Cclik::lowerClearanceSlack(const Eigen::Ref<const VecX>& q) {
  if (lower_pairs_.empty()) return kInf;
  forwardKinematics(robot_.model, data_, q);
  double slack = kInf;
  for (size_t i = 0; i < lower_pairs_.size(); ++i)
    slack = std::min(slack, capsulePairClearance(robot_, data_, lower_pairs_[i]).clearance - lower_floor_[i]);
  return slack;
}

double Cclik::capsuleClearance(const Eigen::Ref<const VecX>& q, std::vector<double>* per_pair, int* which) {
  forwardKinematics(robot_.model, data_, q);
  double dmin = kInf;
  if (per_pair) per_pair->resize(robot_.capsule_pairs.size());
  if (which) *which = -1;
  for (int k = 0; k < static_cast<int>(robot_.capsule_pairs.size()); ++k) {
    const double c = capsulePairClearance(robot_, data_, k).clearance;
    if (per_pair) (*per_pair)[k] = c;
    if (c < dmin && which) *which = k;
    dmin = std::min(dmin, c);
  }
  return dmin;
}

void Cclik::upperBodyStep(const LandmarkFrame& f) {
  const Model& m = robot_.model;
  const Pose X_ref = opt_.tasks_relative_to_pelvis ? X_T_ : basePose(q_);
  const Mat3 RrT = X_ref.R.transpose();
  for (size_t t = 0; t < tasks_.size(); ++t) {
    const int L = tasks_[t].landmark;
    tvalid_[t] = f.valid[L];
    pd_[t] = RrT * (f.p[L] - X_ref.p);
    Rd_[t] = RrT * f.R[L];
  }
  // Base coordinates: the base at the identity, legs and upper body from q_.
  q_local_ = q_;
  q_local_.head<3>().setZero();
  q_local_.segment<4>(3) << 1, 0, 0, 0;

  // Step bounds (fixed for the step): velocity limits and the joint-limit damper.
  const double rs = opt_.limit_security, zeta = std::min(1.0, opt_.limit_gain * dt_);
  dq_total_.setZero();
  const double beta = dt_ * 1.0;
  status_.limits_active = status_.velocity_limited = status_.collision_active = 0;
  // Step bounds, fixed for the step: velocity, joint-limit damper (safety) and acceleration.
  const double acc = opt_.max_acceleration * dt_ * dt_;
  for (int c = 0; c < n_u_; ++c) {
    const double q0 = q_local_(m.jointQ(ub_joints_[c]));
    const double budget = opt_.velocity_scale * vmax_[c] * dt_;
    const double dlo = q0 - lower_[c], dhi = upper_[c] - q0;
    // Braking: the largest step after which the joint can still stop before the limit with
    // steps shrinking by ā Δt² each: δ(δ + a)/(2a) ≤ d  →  δ ≤ a (√(1/4 + 2d/a) − 1/2).
    auto brake = [acc](double d) { return d <= 0 ? 0.0 : acc * (std::sqrt(0.25 + 2 * d / acc) - 0.5); };
    // The damper ζ·distance asks a joint coming fast for a deceleration of ζ·q̇ (a G1 shoulder at
    // 10 rad/s: 200 rad/s²); it never asks for more than ā (the brake above keeps the limit safe), so
    // it does not empty the acceleration box and make the step drop its acceleration bound.
    double lo = std::max({-budget, std::min(-zeta * (dlo - rs), dq_last_(c) + acc), -brake(dlo - rs), -dlo});
    double hi = std::min({budget, std::max(zeta * (dhi - rs), dq_last_(c) - acc), brake(dhi - rs), dhi});
    if (lo > hi) lo = hi = 0.5 * (lo + hi);
    if (locked_[static_cast<size_t>(c)]) lo = hi = 0;  // held where it is (the standing posture): ik_locked_joints
    box_lo_(c) = lo;
    box_hi_(c) = hi;
    acc_lo_(c) = std::max(lo, dq_last_(c) - acc);
    acc_hi_(c) = std::min(hi, dq_last_(c) + acc);
  }
  for (int it = 0; it < opt_.max_iters; ++it) {
    forwardKinematics(m, data_, q_local_);
    taskErrors(it == 0);
    H_.noalias() = Jt_.transpose() * Jt_;
    H_.diagonal().array() += opt_.damping * opt_.damping + opt_.posture_weight;
    g_.noalias() = -Jt_.transpose() * et_;
    for (int c = 0; c < n_u_; ++c)
      g_(c) -= opt_.posture_weight * beta * (q_rest_(c) - q_local_(m.jointQ(ub_joints_[c])));
    int rows = buildCollisionRows();
    // Fallbacks, in order (each flagged in the status): the acceleration bound 2, 4 and 8 times ā, then
    // none (the smallest relaxation that admits the collision rows: a G1 arm's steps on CMU 13_26
    // peaked at 889 rad/s² when the first fallback was "no bound", 192 with the ladder); collision
    // rows only forbidding approach; no collision rows.
    constexpr int kAccelerationLadder = 4;  // attempts 0..3: ā × 1, 2, 4, 8
    QpStatus st = QpStatus::Infeasible;
    for (int attempt = 0; attempt < kAccelerationLadder + 3 && st != QpStatus::Optimal; ++attempt) {
      const bool with_acc = attempt < kAccelerationLadder;
      if (attempt == kAccelerationLadder + 1) {
        for (int r = 0; r < rows; ++r) d_(r) = std::min(d_(r), 0.0);
        status_.qp_fallback = rows > 0;
      }
      if (attempt == kAccelerationLadder + 2) rows = 0;
      const double widen = static_cast<double>((1 << attempt) - 1) * acc;  // the box grows by (2^k − 1) ā Δt²
      bool empty = false;
      for (int c = 0; c < n_u_; ++c) {
        const double lo = with_acc ? std::max(box_lo_(c), acc_lo_(c) - widen) : box_lo_(c);
        const double hi = with_acc ? std::min(box_hi_(c), acc_hi_(c) + widen) : box_hi_(c);
        empty |= lo > hi;
        lb_(c) = lo - dq_total_(c);
        ub_(c) = hi - dq_total_(c);
      }
      if (empty) continue;
      st = qp_.solve(H_, g_, lb_, ub_, C_, d_, rows, dq_);
      if (attempt > 0) status_.acceleration_relaxed = true;
      if (st == QpStatus::NotConvex) break;
    }
    status_.qp_ok = status_.qp_ok && st == QpStatus::Optimal;
    if (st == QpStatus::NotConvex || !dq_.allFinite()) dq_.setZero();
    // Enforce the box exactly (the QP meets it to rounding).
    for (int c = 0; c < n_u_; ++c) dq_(c) = std::min(ub_(c), std::max(lb_(c), dq_(c)));
    for (int c = 0; c < n_u_; ++c) q_local_(m.jointQ(ub_joints_[c])) += dq_(c);
    dq_total_ += dq_;
    if (it == opt_.max_iters - 1) {
      for (int c = 0; c < n_u_; ++c) {
        const bool lo_act = qp_.lowerActive(c), hi_act = qp_.upperActive(c);
        if (!lo_act && !hi_act) continue;
        const double budget = opt_.velocity_scale * vmax_[c] * dt_;
        if (std::abs(dq_total_(c)) >= budget * (1 - 1e-9))
          ++status_.velocity_limited;
        else if ((lo_act && box_lo_(c) > -budget) || (hi_act && box_hi_(c) < budget))
          ++status_.limits_active;
      }
      for (int r = 0; r < rows; ++r) status_.collision_active += qp_.rowActive(r) ? 1 : 0;
    }
  }
  dq_last_ = dq_total_;
  for (int c = 0; c < n_u_; ++c) q_(m.jointQ(ub_joints_[c])) = q_local_(m.jointQ(ub_joints_[c]));

  // Status at the new configuration.
  forwardKinematics(m, data_, q_local_);
  const Pose X_WB = basePose(q_);
  double sq = 0;
  int npos = 0;
  status_.orientation_error = 0;
  status_.converged = true;
  status_.hand_error[0] = status_.hand_error[1] = -1;
  status_.hand_error_local[0] = status_.hand_error_local[1] = -1;
  for (size_t t = 0; t < tasks_.size(); ++t) {
    if (!tvalid_[t]) continue;
    const Task& task = tasks_[t];
    const Pose X = data_.oMi[task.body] * task.placement;
    const double e = (pd_[t] - X.p).norm();
    if (task.w_pos > 0) {
      sq += e * e;
      ++npos;
    }
    if (task.w_rot > 0)
      status_.orientation_error = std::max(status_.orientation_error, log3(Rd_[t] * X.R.transpose()).norm());
    const int side = task.landmark == static_cast<int>(Landmark::RHand)   ? 0
                     : task.landmark == static_cast<int>(Landmark::LHand) ? 1
                                                                          : -1;
    if (side >= 0) {
      status_.hand_error_local[side] = e;
      status_.hand_error[side] = (X_WB.act(X.p) - f.p[task.landmark]).norm();
      if (e > opt_.converged_tolerance) status_.converged = false;
    }
  }
  status_.task_error = npos ? std::sqrt(sq / npos) : 0.0;
  // Clearance at the new configuration (all checked pairs).
  double dmin = kInf;
  updateCapsuleSpheres();
  for (int k = 0; k < static_cast<int>(robot_.capsule_pairs.size()); ++k) {
    const double bound = sphereBound(k);
    dmin = std::min(dmin, bound >= opt_.collision_influence ? bound : capsulePairClearance(robot_, data_, k).clearance);
  }
  status_.min_capsule_distance = dmin;

  pd_prev_ = pd_;
  Rd_prev_ = Rd_;
  tvalid_prev_ = tvalid_;
}

}  // namespace mrac::ik
