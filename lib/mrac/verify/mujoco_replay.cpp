// The only MuJoCo user of the project's libraries (replay.hpp shows no MuJoCo type).
//
// MuJoCo's free joint: qpos = [p_WB, quat_WB (w, x, y, z)], qvel = [ṗ_WB in world coordinates, ω_B in
// body coordinates]; ours v = [ω_B; v_B] in body coordinates, so qvel_lin = R_WB v_B, qvel_ang = ω_B.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "mrac/configuration.hpp"
#include "mrac/crba.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::verify {

namespace {

struct MjDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::mutex g_load_mutex;  // MuJoCo's XML parser keeps global state

std::unique_ptr<mjModel, MjDeleter> loadModel(const std::string& xml) {
  std::lock_guard<std::mutex> lock(g_load_mutex);
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "mrac_replay.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot place the model in its virtual file system");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("MuJoCo rejected the generated MJCF: ") + error);
  return std::unique_ptr<mjModel, MjDeleter>(m);
}

double angleBetween(const Mat3& A, const Mat3& B) {
  const double c = 0.5 * ((A.transpose() * B).trace() - 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::string fmt(double x, int prec = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << x;
  return s.str();
}

// Everything the simulation loop needs about where our coordinates live in MuJoCo.
struct Layout {
  int root_qpos = 0, root_dof = 0, base_body = 0, floor = -1;
  std::vector<int> qpos, dof;           // per actuated joint
  std::vector<int> corner_geoms[2];     // per foot
  std::vector<int> foot_of_geom;        // −1 or the foot
};

Layout layout(const Robot& robot, const mjModel* m) {
  const Model& model = robot.model;
  Layout L;
  const int root = mj_name2id(m, mjOBJ_JOINT, "root");
  if (root < 0 || m->jnt_type[root] != mjJNT_FREE) throw std::runtime_error("MuJoCo model: no free joint 'root'");
  if (m->nq != model.nq || m->nv != model.nv)
    throw std::runtime_error("MuJoCo model: nq/nv " + std::to_string(m->nq) + "/" + std::to_string(m->nv) +
                             " but the robot has " + std::to_string(model.nq) + "/" + std::to_string(model.nv));
  L.root_qpos = m->jnt_qposadr[root];
  L.root_dof = m->jnt_dofadr[root];
  L.base_body = m->jnt_bodyid[root];
  for (int j = 0; j < model.nj; ++j) {
    const std::string& name = model.joint_name[model.bodyOfJoint(j)];
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo model: no joint '" + name + "'");
    L.qpos.push_back(m->jnt_qposadr[id]);
    L.dof.push_back(m->jnt_dofadr[id]);
  }
  L.floor = mj_name2id(m, mjOBJ_GEOM, "floor");
  if (L.floor < 0) throw std::runtime_error("MuJoCo model: no geom 'floor' (write the MJCF with the floor)");
  L.foot_of_geom.assign(m->ngeom, -1);
  for (int s = 0; s < 2; ++s) {
    const FootConfig& f = robot.config.feet[s];
    for (size_t k = 0; k < f.sole_polygon.size(); ++k) {
      const std::string name = soleCornerGeom(f.sole_frame, static_cast<int>(k));
      const int g = mj_name2id(m, mjOBJ_GEOM, name.c_str());
      if (g < 0) throw std::runtime_error("MuJoCo model: no sole corner geom '" + name + "' (write the MJCF with the soles)");
      L.corner_geoms[s].push_back(g);
      L.foot_of_geom[g] = s;
    }
  }
  return L;
}

// m_j of the PD gains: M_jj for the upper body; for a leg joint, whose foot is on the ground, the
// inertia about its axis of everything on the body's side of it (what the joint carries standing:
// an ankle carries the whole robot, while its M_jj is the foot's).
VecX jointInertia(const Robot& robot, const Eigen::Ref<const VecX>& q) {
  const Model& model = robot.model;
  Data data(model);
  VecX I = crba(model, data, q).diagonal().tail(model.nj);
  forwardKinematics(model, data, q);
  for (const ResolvedFoot& foot : robot.feet)
    for (int j : foot.leg_joints) {
      const int b = model.bodyOfJoint(j);
      if (model.joint_type[b] == JointType::Prismatic) continue;
      const Vec3 a = data.oMi[b].R.col(2), p = data.oMi[b].p;
      double carried = 0;
      for (int i = 0; i < model.nb; ++i) {
        if (i >= b && i < model.subtree_end[b]) continue;  // the foot's side of the joint
        const Inertia& in = model.inertia[i];
        const Mat3& R = data.oMi[i].R;
        const Vec3 r = data.oMi[i].act(in.com()) - p;
        carried += a.dot(R * in.inertiaAboutCom() * R.transpose() * a) + in.m * r.cross(a).squaredNorm();
      }
      I(j) = carried;
    }
  return I;
}

void setState(const Model& model, const Layout& L, mjData* d, const double* q, const double* v) {
  const Mat3 R = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  const Vec3 lin = R * Vec3(v[3], v[4], v[5]);
  for (int k = 0; k < 7; ++k) d->qpos[L.root_qpos + k] = q[k];
  for (int k = 0; k < 3; ++k) {
    d->qvel[L.root_dof + k] = lin(k);
    d->qvel[L.root_dof + 3 + k] = v[k];
  }
  for (int j = 0; j < model.nj; ++j) {
    d->qpos[L.qpos[j]] = q[7 + j];
    d->qvel[L.dof[j]] = v[6 + j];
  }
}

}  // namespace

std::string simulatorVersion() { return mj_versionString(); }

ReplayResult replay(const Robot& robot, const std::string& mjcf, const ReplayInput& in, const ReplayOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Model& model = robot.model;
  if (!in.q || !in.v || !in.tau) throw std::invalid_argument("replay: the trajectory tables are missing");
  const int T = in.q->rows();
  if (T < 1) throw std::invalid_argument("replay: the trajectory is empty");
  if (in.q->cols != model.nq || in.v->cols != model.nv || in.tau->cols != model.nv || in.v->rows() != T ||
      in.tau->rows() != T)
    throw std::invalid_argument("replay: the trajectory tables do not fit the robot (nq " + std::to_string(model.nq) +
                                ", nv " + std::to_string(model.nv) + ")");
  if (!(in.rate > 0) || !(opt.timestep > 0) || !(opt.pd_bandwidth > 0) || opt.settle < 0)
    throw std::invalid_argument("replay: rate, timestep and PD bandwidth must be positive, settle >= 0");

  auto m = loadModel(mjcf);
  const Layout L = layout(robot, m.get());
  std::unique_ptr<mjData, MjDeleter> dptr(mj_makeData(m.get()));
  mjData* d = dptr.get();

  // Simulation settings: Euler (implicit joint damping), sub-steps that divide the output period.
  const double period = 1.0 / in.rate;
  const int nsub = std::max(1, static_cast<int>(std::ceil(period / opt.timestep - 1e-9)));
  m->opt.timestep = period / nsub;
  m->opt.integrator = mjINT_EULER;
  for (int g : {L.floor}) {
    m->geom_friction[3 * g] = opt.friction;
    m->geom_solref[mjNREF * g] = opt.contact_timeconst;
    m->geom_solref[mjNREF * g + 1] = 1.0;
  }
  for (int s = 0; s < 2; ++s)
    for (int g : L.corner_geoms[s]) {
      m->geom_friction[3 * g] = opt.friction;
      m->geom_solref[mjNREF * g] = opt.contact_timeconst;
      m->geom_solref[mjNREF * g + 1] = 1.0;
    }

  // Gains scaled by each joint's inertia at the first state.
  std::vector<bool> leg(model.nj, false);
  for (const ResolvedFoot& foot : robot.feet)
    for (int j : foot.leg_joints) leg[j] = true;
  const VecX inertia = jointInertia(robot, Eigen::Map<const VecX>(&in.q->data[0], model.nq));
  VecX kp(model.nj), kd(model.nj), effort(model.nj);
  for (int j = 0; j < model.nj; ++j) {
    const double w = 2.0 * M_PI * (leg[j] ? opt.pd_leg_bandwidth : opt.pd_bandwidth);
    const double mj = inertia(j) + opt.pd_min_inertia;
    kp(j) = w * w * mj;
    kd(j) = 2.0 * opt.pd_damping_ratio * w * mj;
    m->dof_damping[L.dof[j]] = kd(j);
    effort(j) = opt.clamp_torques && model.effort_limit[j] > 0 ? model.effort_limit[j] : INFINITY;
  }

  ReplayResult res;
  res.options = opt;
  res.trajectory_steps = T;
  ReplaySeries& S = res.series;
  for (Table* t : {&S.time, &S.cop, &S.foot_cop[0], &S.foot_cop[1], &S.foot_force[0], &S.foot_force[1], &S.corners[0],
                   &S.corners[1], &S.slip[0], &S.slip[1], &S.base_height, &S.base_tilt, &S.base_error,
                   &S.tracking_error, &S.torque_use})
    t->reserve(T);
  for (int s = 0; s < 2; ++s) res.corners_per_foot[s] = static_cast<int>(L.corner_geoms[s].size());

  const double* q0 = &in.q->data[0];
  const double* tau0 = &in.tau->data[0];
  VecX zero_v = VecX::Zero(model.nv);
  setState(model, L, d, q0, zero_v.data());
  mj_forward(m.get(), d);

  auto soleCentre = [&](int s) {
    Vec2 c = Vec2::Zero();
    for (int g : L.corner_geoms[s]) c += Vec2(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1]);
    return Vec2(c / static_cast<double>(L.corner_geoms[s].size()));
  };
  const Vec2 sole0[2] = {soleCentre(0), soleCentre(1)};

  VecX qr(model.nq), vr(model.nv), tr(model.nv);
  double torque_use = 0;
  bool saturated = false;
  // One simulation step towards the reference (qr, vr, tr): controls from the state after mj_step1.
  auto control = [&]() {
    for (int j = 0; j < model.nj; ++j) {
      const double qd = d->qvel[L.dof[j]];
      const double cmd = tr(6 + j) + kp(j) * (qr(7 + j) - d->qpos[L.qpos[j]]) + kd(j) * vr(6 + j);
      // Implicit damping adds −k_d q̇: the joint's total torque is cmd − k_d q̇, clamped to the limit.
      const double total = std::clamp(cmd - kd(j) * qd, -effort(j), effort(j));
      if (total != cmd - kd(j) * qd) saturated = true;
      d->qfrc_applied[L.dof[j]] = total + kd(j) * qd;
      if (model.effort_limit[j] > 0)
        torque_use = std::max(torque_use, std::abs(total) / model.effort_limit[j]);
    }
  };
  auto reference = [&](int k, double s) {  // linear interpolation between rows k and k + 1
    const int k1 = std::min(k + 1, T - 1);
    auto row = [](const Table& t, int r) { return Eigen::Map<const VecX>(&t.data[static_cast<size_t>(r) * t.cols], t.cols); };
    vr = (1 - s) * row(*in.v, k) + s * row(*in.v, k1);
    tr = row(*in.tau, k);  // zero-order hold: τ_k produced α_k over the whole step
    qr.tail(model.nj) = (1 - s) * row(*in.q, k).tail(model.nj) + s * row(*in.q, k1).tail(model.nj);
  };

  // Settle: hold the first pose at rest so the contacts take the load.
  qr = Eigen::Map<const VecX>(q0, model.nq);
  vr.setZero();
  tr = Eigen::Map<const VecX>(tau0, model.nv);
  const int settle_steps = static_cast<int>(std::round(opt.settle / m->opt.timestep));
  for (int i = 0; i < settle_steps; ++i) {
    mj_step1(m.get(), d);
    control();
    mj_step2(m.get(), d);
  }
  torque_use = 0;
  saturated = false;

  double not_flat_run[2] = {0, 0};
  std::vector<double> corner_lift[2];
  double sq_track = 0;
  int n_track = 0;
  res.min_total_normal_force = INFINITY;
  for (int k = 0; k < T; ++k) {
    const double t = k * period;
    for (int i = 0; i < nsub; ++i) {
      reference(k, static_cast<double>(i) / nsub);
      mj_step1(m.get(), d);
      control();
      if (i > 0) {
        mj_step2(m.get(), d);
        continue;
      }
      // Kinematics at t (mj_step1 computed them for the state at t).
      const Eigen::Map<const VecX> qref_k(&in.q->data[static_cast<size_t>(k) * model.nq], model.nq);
      const Mat3 R_sim = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * L.base_body);
      const Mat3 R_ref = Eigen::Quaterniond(qref_k(3), qref_k(4), qref_k(5), qref_k(6)).normalized().toRotationMatrix();
      const double z_sim = d->xpos[3 * L.base_body + 2];
      double track = 0;
      for (int j = 0; j < model.nj; ++j) {
        const double e = std::abs(d->qpos[L.qpos[j]] - qref_k(7 + j));
        track = std::max(track, e);
        sq_track += e * e;
        ++n_track;
      }
      Vec2 slip[2];
      for (int s = 0; s < 2; ++s) {
        slip[s] = soleCentre(s) - sole0[s];
        corner_lift[s].clear();
        for (int g : L.corner_geoms[s]) corner_lift[s].push_back(d->geom_xpos[3 * g + 2] - m->geom_size[3 * g]);
      }
      mj_step2(m.get(), d);  // constraint forces for the state at t, then the integration

      // Contact forces on each foot (MuJoCo: the contact force acts on geom2 along the normal, which
      // points from geom1 to geom2).
      Vec3 F[2] = {Vec3::Zero(), Vec3::Zero()}, N[2] = {Vec3::Zero(), Vec3::Zero()};
      for (int c = 0; c < d->ncon; ++c) {
        const mjContact& con = d->contact[c];
        int g = -1;
        double sign = 1.0;
        if (con.geom2 >= 0 && L.foot_of_geom[con.geom2] >= 0) g = con.geom2;
        else if (con.geom1 >= 0 && L.foot_of_geom[con.geom1] >= 0) { g = con.geom1; sign = -1.0; }
        if (g < 0 || (con.geom1 != L.floor && con.geom2 != L.floor)) continue;
        mjtNum f6[6];
        mj_contactForce(m.get(), d, c, f6);
        const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> frame(con.frame);
        const Vec3 f = sign * (frame.transpose() * Vec3(f6[0], f6[1], f6[2]));
        const Vec3 p(con.pos[0], con.pos[1], con.pos[2]);
        const int s = L.foot_of_geom[g];
        F[s] += f;
        N[s] += p.cross(f);
      }
      auto cop = [](const Vec3& f, const Vec3& n, const Vec2& fallback) {
        return f.z() > 1e-6 ? Vec3(-n.y() / f.z(), n.x() / f.z(), 0.0) : Vec3(fallback.x(), fallback.y(), 0.0);
      };
      const Vec3 Ft = F[0] + F[1], Nt = N[0] + N[1];
      S.time.append(t);
      S.cop.append(cop(Ft, Nt, 0.5 * (soleCentre(0) + soleCentre(1))));
      for (int s = 0; s < 2; ++s) {
        S.foot_cop[s].append(cop(F[s], N[s], soleCentre(s)));
        S.foot_force[s].append(F[s]);
        int n = 0;  // corners on the floor: lowest point within lift_tolerance of it
        for (size_t c = 0; c < L.corner_geoms[s].size(); ++c) {
          n += corner_lift[s][c] <= opt.lift_tolerance;
          res.max_lift[s] = std::max(res.max_lift[s], corner_lift[s][c]);
        }
        S.corners[s].append(static_cast<double>(n));
        S.slip[s].append(slip[s].norm());
        res.max_slip[s] = std::max(res.max_slip[s], slip[s].norm());
        if (n < res.corners_per_foot[s]) {
          res.not_flat_time[s] += period;
          not_flat_run[s] += period;
          if (not_flat_run[s] >= opt.tip_time - 1e-12 && res.tip_time < 0) res.tip_time = t - not_flat_run[s] + period;
        } else {
          not_flat_run[s] = 0;
        }
        if (slip[s].norm() > opt.slip_limit && res.slide_time < 0) res.slide_time = t;
      }
      const double base_err = angleBetween(R_ref, R_sim);
      S.base_height.append(z_sim);
      S.base_tilt.append(std::acos(std::clamp(R_sim(2, 2), -1.0, 1.0)));
      S.base_error.append(base_err);
      S.tracking_error.append(track);
      res.min_total_normal_force = std::min(res.min_total_normal_force, Ft.z());
      res.max_total_normal_force = std::max(res.max_total_normal_force, Ft.z());
      res.max_base_error = std::max(res.max_base_error, base_err);
      res.max_tracking_error = std::max(res.max_tracking_error, track);
      res.steps = k + 1;
      const bool diverged = d->warning[mjWARN_BADQACC].number > 0 || !std::isfinite(z_sim);
      if (diverged || qref_k(2) - z_sim > opt.fall_height || base_err > opt.fall_tilt) {
        res.fall_time = t;
        if (diverged) res.reasons.push_back("the simulation diverged at t = " + fmt(t) + " s (MuJoCo: bad acceleration)");
        break;
      }
    }
    S.torque_use.append(torque_use);
    res.max_torque_use = std::max(res.max_torque_use, torque_use);
    if (saturated) res.saturated_time += period;
    torque_use = 0;
    saturated = false;
    if (res.fall_time >= 0) break;
  }
  if (S.torque_use.rows() > S.time.rows()) S.torque_use.data.resize(S.time.rows());
  res.rms_tracking_error = n_track ? std::sqrt(sq_track / n_track) : 0.0;
  if (!std::isfinite(res.min_total_normal_force)) res.min_total_normal_force = 0;

  // Verdict.
  const double weight = model.total_mass * -model.gravity.z();
  if (res.fall_time >= 0) {
    res.verdict = ReplayVerdict::Falls;
    res.reasons.insert(res.reasons.begin(), "falls at t = " + fmt(res.fall_time) + " s (pelvis " +
                                                fmt(100 * (in.q->data[static_cast<size_t>(res.steps - 1) * model.nq + 2] -
                                                           S.base_height(res.steps - 1, 0)), 1) +
                                                " cm below and " + fmt(S.base_error(res.steps - 1, 0), 2) +
                                                " rad from its reference)");
  } else if (res.tip_time >= 0) {
    res.verdict = ReplayVerdict::Tips;
  } else if (res.slide_time >= 0) {
    res.verdict = ReplayVerdict::Slides;
  }
  if (res.tip_time >= 0)
    res.reasons.push_back("a foot tips at t = " + fmt(res.tip_time) + " s (a sole corner more than " + fmt(1000 * opt.lift_tolerance, 1) + " mm above the floor; right " +
                          fmt(res.not_flat_time[0], 2) + " s, left " + fmt(res.not_flat_time[1], 2) + " s not flat)");
  if (res.slide_time >= 0)
    res.reasons.push_back("a foot slides at t = " + fmt(res.slide_time) + " s (largest slip right " +
                          fmt(100 * res.max_slip[0], 1) + " cm, left " + fmt(100 * res.max_slip[1], 1) + " cm, limit " +
                          fmt(100 * opt.slip_limit, 1) + " cm)");
  if (res.verdict == ReplayVerdict::Stands)
    res.reasons.push_back("stands: feet flat, slip under " + fmt(100 * opt.slip_limit, 1) + " cm (right " +
                          fmt(100 * res.max_slip[0], 2) + ", left " + fmt(100 * res.max_slip[1], 2) +
                          " cm), pelvis within " + fmt(res.max_base_error, 3) + " rad of its reference");
  if (res.saturated_time > 0)
    res.reasons.push_back("joint torques saturated at their URDF limits for " + fmt(res.saturated_time, 2) + " s");
  if (res.max_total_normal_force > 3 * weight)
    res.reasons.push_back("impacts: the floor pushes up to " + fmt(res.max_total_normal_force / weight, 1) +
                          " body weights");
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace mrac::verify
