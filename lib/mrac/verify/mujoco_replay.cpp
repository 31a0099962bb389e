// The only MuJoCo user of the project's libraries (replay.hpp and closed_loop.hpp show no MuJoCo
// type): the PD replay of a trajectory and the closed loop with the MRAC filter, sharing the model
// set-up, the contact measurement and the verdict.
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
#include "mrac/verify/closed_loop.hpp"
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
  std::vector<int> qpos, dof;  // per actuated joint
  std::vector<int> corner_geoms[2];  // per foot
  std::vector<int> foot_of_geom;  // −1 or the foot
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
      if (g < 0)
        throw std::runtime_error("MuJoCo model: no sole corner geom '" + name + "' (write the MJCF with the soles)");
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

void setMjState(const Model& model, const Layout& L, mjData* d, const double* q, const double* v) {
  const Mat3 R = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  const Vec3 lin = R * Vec3(v[3], v[4], v[5]);
  for (int k = 0; k < 7; ++k) d->qpos[L.root_qpos + k] = q[k];
  for (int k = 0; k < 3; ++k) {
    d->qvel[L.root_dof + k] = lin(k);
    d->qvel[L.root_dof + 3 + k] = v[k];
  }
  for (int j = 0; j < model.nj; ++j) {
    d->qpos[L.qpos[j]] = q[model.jointQ(j)];
    d->qvel[L.dof[j]] = v[model.jointV(j)];
  }
}

// Our (q, v) from MuJoCo's state (the inverse of setMjState).
void getMjState(const Model& model, const Layout& L, const mjData* d, VecX& q, VecX& v) {
  for (int k = 0; k < 7; ++k) q(k) = d->qpos[L.root_qpos + k];
  const Mat3 R = Eigen::Quaterniond(q(3), q(4), q(5), q(6)).normalized().toRotationMatrix();
  const Vec3 lin(d->qvel[L.root_dof], d->qvel[L.root_dof + 1], d->qvel[L.root_dof + 2]);
  v.head<3>() = Vec3(d->qvel[L.root_dof + 3], d->qvel[L.root_dof + 4], d->qvel[L.root_dof + 5]);
  v.segment<3>(3) = R.transpose() * lin;
  for (int j = 0; j < model.nj; ++j) {
    q(model.jointQ(j)) = d->qpos[L.qpos[j]];
    v(model.jointV(j)) = d->qvel[L.dof[j]];
  }
}

// A loaded simulation: the model with the replay's integrator and contact settings, its data, where
// our coordinates live in it, and `nsub` MuJoCo steps per `period` (the output or control period).
struct Simulation {
  std::unique_ptr<mjModel, MjDeleter> model;
  std::unique_ptr<mjData, MjDeleter> data;
  Layout L;
  int nsub = 1;
  Vec2 sole0[2] = {Vec2::Zero(), Vec2::Zero()};

  Vec2 soleCentre(int s) const {
    Vec2 c = Vec2::Zero();
    for (int g : L.corner_geoms[s]) c += Vec2(data->geom_xpos[3 * g], data->geom_xpos[3 * g + 1]);
    return Vec2(c / static_cast<double>(L.corner_geoms[s].size()));
  }
};

Simulation openSimulation(const Robot& robot, const std::string& mjcf, double period, const ReplayOptions& opt) {
  Simulation sim;
  sim.model = loadModel(mjcf);
  sim.L = layout(robot, sim.model.get());
  sim.data.reset(mj_makeData(sim.model.get()));
  mjModel* m = sim.model.get();
  // Euler (implicit joint damping), sub-steps that divide the period.
  sim.nsub = std::max(1, static_cast<int>(std::ceil(period / opt.timestep - 1e-9)));
  m->opt.timestep = period / sim.nsub;
  m->opt.integrator = mjINT_EULER;
  for (int g : {sim.L.floor}) {
    m->geom_friction[3 * g] = opt.friction;
    m->geom_solref[mjNREF * g] = opt.contact_timeconst;
    m->geom_solref[mjNREF * g + 1] = 1.0;
  }
  for (int s = 0; s < 2; ++s)
    for (int g : sim.L.corner_geoms[s]) {
      m->geom_friction[3 * g] = opt.friction;
      m->geom_solref[mjNREF * g] = opt.contact_timeconst;
      m->geom_solref[mjNREF * g + 1] = 1.0;
    }
  return sim;
}

// Places the robot at rest in q0 and records where the soles start (slip is measured from there).
void startAt(const Model& model, Simulation& sim, const double* q0) {
  VecX zero_v = VecX::Zero(model.nv);
  setMjState(model, sim.L, sim.data.get(), q0, zero_v.data());
  mj_forward(sim.model.get(), sim.data.get());
  for (int s = 0; s < 2; ++s) sim.sole0[s] = sim.soleCentre(s);
}

// What is measured at one recorded step: `before` after mj_step1 (the kinematics of the state at t),
// `after` after mj_step2 (the contact forces at t); `after` appends the row to the series and
// updates the summary, and says whether the robot has fallen (or MuJoCo diverged).
class StepMeter {
 public:
  StepMeter(const Simulation& sim, const ReplayOptions& opt, ReplayResult& res, const Table* stance)
      : sim_(sim), opt_(opt), res_(res), stance_(stance) {
    res_.min_total_normal_force = INFINITY;
    res_.stepping = stance_ != nullptr;
    for (int s = 0; s < 2; ++s) anchor_[s] = sim_.sole0[s];
  }

  // Stepping: whether foot s stands at step k (time t), and from where its slip is measured: a stance
  // that began after the start is re-anchored at the foot's position until landing_grace has passed.
  void stance(int k, double t) {
    for (int s = 0; s < 2; ++s) {
      const bool stands = stance_ == nullptr || (*stance_)(k, s) != 0;
      if (stands && !standing_[s] && k > 0) {
        stance_from_[s] = t;
        ++res_.landings;
      }
      standing_[s] = stands;
      checked_[s] = stands && (k == 0 || stance_ == nullptr || t - stance_from_[s] >= opt_.landing_grace - 1e-12);
      if (stands && !checked_[s]) anchor_[s] = sim_.soleCentre(s);
    }
  }

  void before() {
    const mjData* d = sim_.data.get();
    const mjModel* m = sim_.model.get();
    R_sim_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * sim_.L.base_body);
    z_sim_ = d->xpos[3 * sim_.L.base_body + 2];
    p_sim_ = Vec3(d->xpos[3 * sim_.L.base_body], d->xpos[3 * sim_.L.base_body + 1], z_sim_);
    for (int s = 0; s < 2; ++s) {
      slip_[s] = checked_[s] ? Vec2(sim_.soleCentre(s) - anchor_[s]) : Vec2(Vec2::Zero());
      corner_lift_[s].clear();
      for (int g : sim_.L.corner_geoms[s]) corner_lift_[s].push_back(d->geom_xpos[3 * g + 2] - m->geom_size[3 * g]);
    }
  }

  bool after(double t, double period, int k, const Mat3& R_ref, double z_ref, double track) {
    const mjData* d = sim_.data.get();
    const mjModel* m = sim_.model.get();
    const Layout& L = sim_.L;
    ReplaySeries& S = res_.series;
    // Contact forces on each foot (MuJoCo: the contact force acts on geom2 along the normal, which
    // points from geom1 to geom2).
    Vec3 F[2] = {Vec3::Zero(), Vec3::Zero()}, N[2] = {Vec3::Zero(), Vec3::Zero()};
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      int g = -1;
      double sign = 1.0;
      if (con.geom2 >= 0 && L.foot_of_geom[con.geom2] >= 0)
        g = con.geom2;
      else if (con.geom1 >= 0 && L.foot_of_geom[con.geom1] >= 0) {
        g = con.geom1;
        sign = -1.0;
      }
      if (g < 0 || (con.geom1 != L.floor && con.geom2 != L.floor)) continue;
      mjtNum f6[6];
      mj_contactForce(m, d, c, f6);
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
    S.cop.append(cop(Ft, Nt, 0.5 * (sim_.soleCentre(0) + sim_.soleCentre(1))));
    for (int s = 0; s < 2; ++s) {
      S.foot_cop[s].append(cop(F[s], N[s], sim_.soleCentre(s)));
      S.foot_force[s].append(F[s]);
      int n = 0;  // corners on the floor: lowest point within lift_tolerance of it
      step_lift_[s] = -INFINITY;
      for (size_t c = 0; c < L.corner_geoms[s].size(); ++c) {
        n += corner_lift_[s][c] <= opt_.lift_tolerance;
        res_.max_lift[s] = std::max(res_.max_lift[s], corner_lift_[s][c]);
        step_lift_[s] = std::max(step_lift_[s], corner_lift_[s][c]);
      }
      S.corners[s].append(static_cast<double>(n));
      S.slip[s].append(slip_[s].norm());
      res_.max_slip[s] = std::max(res_.max_slip[s], slip_[s].norm());
      if (n < res_.corners_per_foot[s] && checked_[s]) {  // a standing foot not flat (a swing foot is off)
        res_.not_flat_time[s] += period;
        not_flat_run_[s] += period;
        if (not_flat_run_[s] >= opt_.tip_time - 1e-12 && res_.tip_time < 0)
          res_.tip_time = t - not_flat_run_[s] + period;
      } else {
        not_flat_run_[s] = 0;
      }
      if (slip_[s].norm() > opt_.slip_limit && res_.slide_time < 0) res_.slide_time = t;
    }
    const double base_err = angleBetween(R_ref, R_sim_);
    S.base_height.append(z_sim_);
    S.base_tilt.append(std::acos(std::clamp(R_sim_(2, 2), -1.0, 1.0)));
    S.base_error.append(base_err);
    S.tracking_error.append(track);
    res_.min_total_normal_force = std::min(res_.min_total_normal_force, Ft.z());
    res_.max_total_normal_force = std::max(res_.max_total_normal_force, Ft.z());
    res_.max_base_error = std::max(res_.max_base_error, base_err);
    res_.max_tracking_error = std::max(res_.max_tracking_error, track);
    res_.steps = k + 1;
    const bool diverged = d->warning[mjWARN_BADQACC].number > 0 || !std::isfinite(z_sim_);
    if (diverged || z_ref - z_sim_ > opt_.fall_height || base_err > opt_.fall_tilt) {
      res_.fall_time = t;
      if (diverged)
        res_.reasons.push_back("the simulation diverged at t = " + fmt(t) + " s (MuJoCo: bad acceleration)");
      return true;
    }
    return false;
  }

  const Vec3& pelvis() const { return p_sim_; }
  double stepLift(int s) const { return step_lift_[s]; }  // highest corner of foot s at the last step

 private:
  const Simulation& sim_;
  const ReplayOptions& opt_;
  ReplayResult& res_;
  Mat3 R_sim_ = Mat3::Identity();
  double z_sim_ = 0;
  Vec3 p_sim_ = Vec3::Zero();
  Vec2 slip_[2] = {Vec2::Zero(), Vec2::Zero()};
  std::vector<double> corner_lift_[2];
  double step_lift_[2] = {0, 0};
  double not_flat_run_[2] = {0, 0};
  const Table* stance_;  // null: both feet stand throughout
  bool standing_[2] = {true, true}, checked_[2] = {true, true};
  double stance_from_[2] = {0, 0};
  Vec2 anchor_[2];  // where a standing foot's slip is measured from
};

// The verdict and its sentences from the summary figures. `z_ref_last`: the reference pelvis height
// at the last step simulated; `stop_reason`, when given, replaces the pelvis sentence of a fall.
void judge(ReplayResult& res, const ReplayOptions& opt, double weight, double z_ref_last,
           const std::string& stop_reason = "") {
  const ReplaySeries& S = res.series;
  if (res.fall_time >= 0) {
    res.verdict = ReplayVerdict::Falls;
    res.reasons.insert(res.reasons.begin(), !stop_reason.empty()
                                                ? "falls at t = " + fmt(res.fall_time) + " s: " + stop_reason
                                                : "falls at t = " + fmt(res.fall_time) + " s (pelvis " +
                                                      fmt(100 * (z_ref_last - S.base_height(res.steps - 1, 0)), 1) +
                                                      " cm below and " + fmt(S.base_error(res.steps - 1, 0), 2) +
                                                      " rad from its reference)");
  } else if (res.tip_time >= 0) {
    res.verdict = ReplayVerdict::Tips;
  } else if (res.slide_time >= 0) {
    res.verdict = ReplayVerdict::Slides;
  }
  const std::string standing = res.stepping ? "a standing foot" : "a foot";
  if (res.tip_time >= 0)
    res.reasons.push_back(standing + " tips at t = " + fmt(res.tip_time) + " s (a sole corner more than " +
                          fmt(1000 * opt.lift_tolerance, 1) + " mm above the floor; right " +
                          fmt(res.not_flat_time[0], 2) + " s, left " + fmt(res.not_flat_time[1], 2) + " s not flat)");
  if (res.slide_time >= 0)
    res.reasons.push_back(standing + " slides at t = " + fmt(res.slide_time) + " s (largest slip right " +
                          fmt(100 * res.max_slip[0], 1) + " cm, left " + fmt(100 * res.max_slip[1], 1) + " cm, limit " +
                          fmt(100 * opt.slip_limit, 1) + " cm)");
  if (res.verdict == ReplayVerdict::Stands)
    res.reasons.push_back(
        (res.stepping && res.landings > 0
             ? "walks the clip (" + std::to_string(res.landings) + " landings): standing feet flat, slip under "
             : std::string("stands: feet flat, slip under ")) +
        fmt(100 * opt.slip_limit, 1) + " cm (right " + fmt(100 * res.max_slip[0], 2) + ", left " +
        fmt(100 * res.max_slip[1], 2) + " cm), pelvis within " + fmt(res.max_base_error, 3) + " rad of its reference");
  if (res.saturated_time > 0)
    res.reasons.push_back("joint torques saturated at their URDF limits for " + fmt(res.saturated_time, 2) + " s");
  if (res.max_total_normal_force > 3 * weight)
    res.reasons.push_back("impacts: the floor pushes up to " + fmt(res.max_total_normal_force / weight, 1) +
                          " body weights");
}

// The replay's input: the three tables of the robot's sizes, as many rows each, and positive rates.
void checkReplayInput(const Model& model, const ReplayInput& in, const ReplayOptions& opt) {
  if (!in.q || !in.v || !in.tau) throw std::invalid_argument("replay: the trajectory tables are missing");
  const int T = in.q->rows();
  if (T < 1) throw std::invalid_argument("replay: the trajectory is empty");
  if (in.q->cols != model.nq || in.v->cols != model.nv || in.tau->cols != model.nv || in.v->rows() != T ||
      in.tau->rows() != T)
    throw std::invalid_argument("replay: the trajectory tables do not fit the robot (nq " + std::to_string(model.nq) +
                                ", nv " + std::to_string(model.nv) + ")");
  if (!(in.rate > 0) || !(opt.timestep > 0) || !(opt.pd_bandwidth > 0) || opt.settle < 0)
    throw std::invalid_argument("replay: rate, timestep and PD bandwidth must be positive, settle >= 0");
  if (in.stance && (in.stance->cols != 2 || in.stance->rows() != T))
    throw std::invalid_argument("replay: the stance table has " + std::to_string(in.stance->rows()) + " x " +
                                std::to_string(in.stance->cols) + " entries for " + std::to_string(T) +
                                " steps x 2 feet");
  if (!(opt.landing_grace >= 0)) throw std::invalid_argument("replay: landing_grace must be >= 0");
}

// The joint PD of the position-controlled robot: gains scaled by each joint's inertia at the first
// state q0 (legs at their own bandwidth), the damping set in MuJoCo as implicit joint damping, and the
// torque limits (infinite unless clamp_torques).
struct PdGains {
  VecX kp, kd, effort;
};
PdGains pdGains(const Robot& robot, Simulation& sim, const Eigen::Ref<const VecX>& q0, const ReplayOptions& opt) {
  const Model& model = robot.model;
  std::vector<bool> leg(model.nj, false);
  for (const ResolvedFoot& foot : robot.feet)
    for (int j : foot.leg_joints) leg[j] = true;
  const VecX inertia = jointInertia(robot, q0);
  PdGains g{VecX(model.nj), VecX(model.nj), VecX(model.nj)};
  for (int j = 0; j < model.nj; ++j) {
    const double w = 2.0 * M_PI * (leg[j] ? opt.pd_leg_bandwidth : opt.pd_bandwidth);
    const double mj = inertia(j) + opt.pd_min_inertia;
    g.kp(j) = w * w * mj;
    g.kd(j) = 2.0 * opt.pd_damping_ratio * w * mj;
    sim.model->dof_damping[sim.L.dof[j]] = g.kd(j);
    g.effort(j) = opt.clamp_torques && model.effort_limit[j] > 0 ? model.effort_limit[j] : INFINITY;
  }
  return g;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string simulatorVersion() { return mj_versionString(); }

ReplayResult replay(const Robot& robot, const std::string& mjcf, const ReplayInput& in, const ReplayOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Model& model = robot.model;
  checkReplayInput(model, in, opt);
  const int T = in.q->rows();

  const double period = 1.0 / in.rate;
  Simulation sim = openSimulation(robot, mjcf, period, opt);
  mjModel* m = sim.model.get();
  mjData* d = sim.data.get();
  const Layout& L = sim.L;
  const int nsub = sim.nsub;

  const PdGains g = pdGains(robot, sim, Eigen::Map<const VecX>(&in.q->data[0], model.nq), opt);
  const VecX &kp = g.kp, &kd = g.kd, &effort = g.effort;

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
  startAt(model, sim, q0);

  VecX qr(model.nq), vr(model.nv), tr(model.nv);
  double torque_use = 0;
  bool saturated = false;
  // One simulation step towards the reference (qr, vr, tr): controls from the state after mj_step1.
  auto control = [&]() {
    for (int j = 0; j < model.nj; ++j) {
      const double qd = d->qvel[L.dof[j]];
      const double cmd =
          tr(model.jointV(j)) + kp(j) * (qr(model.jointQ(j)) - d->qpos[L.qpos[j]]) + kd(j) * vr(model.jointV(j));
      // Implicit damping adds −k_d q̇: the joint's total torque is cmd − k_d q̇, clamped to the limit.
      const double total = std::clamp(cmd - kd(j) * qd, -effort(j), effort(j));
      if (total != cmd - kd(j) * qd) saturated = true;
      d->qfrc_applied[L.dof[j]] = total + kd(j) * qd;
      if (model.effort_limit[j] > 0) torque_use = std::max(torque_use, std::abs(total) / model.effort_limit[j]);
    }
  };
  auto reference = [&](int k, double s) {  // linear interpolation between rows k and k + 1
    const int k1 = std::min(k + 1, T - 1);
    auto row = [](const Table& t, int r) {
      return Eigen::Map<const VecX>(&t.data[static_cast<size_t>(r) * t.cols], t.cols);
    };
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
    mj_step1(m, d);
    control();
    mj_step2(m, d);
  }
  torque_use = 0;
  saturated = false;

  StepMeter meter(sim, opt, res, in.stance);
  double sq_track = 0;
  int n_track = 0;
  for (int k = 0; k < T; ++k) {
    const double t = k * period;
    for (int i = 0; i < nsub; ++i) {
      reference(k, static_cast<double>(i) / nsub);
      mj_step1(m, d);
      control();
      if (i > 0) {
        mj_step2(m, d);
        continue;
      }
      // Kinematics at t (mj_step1 computed them for the state at t).
      const Eigen::Map<const VecX> qref_k(&in.q->data[static_cast<size_t>(k) * model.nq], model.nq);
      const Mat3 R_ref = Eigen::Quaterniond(qref_k(3), qref_k(4), qref_k(5), qref_k(6)).normalized().toRotationMatrix();
      double track = 0;
      for (int j = 0; j < model.nj; ++j) {
        const double e = std::abs(d->qpos[L.qpos[j]] - qref_k(model.jointQ(j)));
        track = std::max(track, e);
        sq_track += e * e;
        ++n_track;
      }
      meter.stance(k, t);
      meter.before();
      mj_step2(m, d);  // constraint forces for the state at t, then the integration
      if (meter.after(t, period, k, R_ref, qref_k(2), track)) break;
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

  const double weight = model.total_mass * -model.gravity.z();
  judge(res, opt, weight, res.steps > 0 ? in.q->data[static_cast<size_t>(res.steps - 1) * model.nq + 2] : 0.0);
  res.wall_seconds = seconds(wall0);
  return res;
}

ClosedLoopResult closedLoopReplay(const Robot& robot, const std::string& mjcf, const ClosedLoopInput& in,
                                  const ClosedLoopOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Model& model = robot.model;
  if (!in.q || !in.v || !in.a) throw std::invalid_argument("closed loop: the reference tables are missing");
  const int T = in.q->rows();
  if (T < 1) throw std::invalid_argument("closed loop: the reference is empty");
  if (in.q->cols != model.nq || in.v->cols != model.nv || in.a->cols != model.nv || in.v->rows() != T ||
      in.a->rows() != T)
    throw std::invalid_argument("closed loop: the reference tables do not fit the robot (nq " +
                                std::to_string(model.nq) + ", nv " + std::to_string(model.nv) + ")");
  if (!(in.rate > 0) || !(opt.control_rate > 0) || !(opt.sim.timestep > 0) || !(opt.sim.settle >= 0))
    throw std::invalid_argument("closed loop: rates and time step must be positive, settle >= 0");

  const ReplayOptions& so = opt.sim;
  const double period = 1.0 / opt.control_rate;
  Simulation sim = openSimulation(robot, mjcf, period, so);
  mjModel* m = sim.model.get();
  mjData* d = sim.data.get();
  const Layout& L = sim.L;

  ClosedLoopResult out;
  out.simulator = mj_versionString();
  out.control_rate = opt.control_rate;
  out.substeps = sim.nsub;
  out.support_margin = opt.filter.support_margin;
  out.modification = opt.filter.modification;
  out.distribution = opt.filter.distribution;
  ReplayResult& res = out.replay;
  res.options = so;
  ReplaySeries& S = res.series;
  ClosedLoopSeries& F = out.filter;
  F.tau = Table(model.nj);
  const int N = static_cast<int>(std::floor((T - 1) / in.rate * opt.control_rate + 1e-9)) + 1;  // control steps
  res.trajectory_steps = N;
  for (Table* t : {&S.time,          &S.cop,           &S.foot_cop[0], &S.foot_cop[1],     &S.foot_force[0],
                   &S.foot_force[1], &S.corners[0],    &S.corners[1],  &S.slip[0],         &S.slip[1],
                   &S.base_height,   &S.base_tilt,     &S.base_error,  &S.tracking_error,  &S.torque_use,
                   &F.zmp_reference, &F.zmp_commanded, &F.zmp_output,  &F.output_distance, &F.mode,
                   &F.delta,         &F.torso_error,   &F.lift[0],     &F.lift[1],         &F.tau})
    t->reserve(N);
  for (int s = 0; s < 2; ++s) res.corners_per_foot[s] = static_cast<int>(L.corner_geoms[s].size());

  std::vector<bool> leg(model.nj, false);
  for (const ResolvedFoot& foot : robot.feet)
    for (int j : foot.leg_joints) leg[j] = true;
  VecX effort(model.nj);
  for (int j = 0; j < model.nj; ++j)
    effort(j) = so.clamp_torques && model.effort_limit[j] > 0 ? model.effort_limit[j] : INFINITY;

  // The reference at time t: linear between output rows (the base orientation normalised).
  auto row = [](const Table& t, int r) {
    return Eigen::Map<const VecX>(&t.data[static_cast<size_t>(r) * t.cols], t.cols);
  };
  VecX qr(model.nq), vr(model.nv), ar(model.nv);
  // The torso preview's velocity and acceleration per output row: its plan's central differences (zero
  // beyond the ends), zmp_preview.cpp.
  const bool has_preview = in.preview && in.preview->rows() == T && in.preview->cols == 3;
  Table preview_v(3), preview_a(3);
  if (has_preview) {
    auto at = [&](int k, int c) { return k < 0 || k >= T ? 0.0 : (*in.preview)(k, c); };
    Vec3 dv, da;
    for (int k = 0; k < T; ++k) {
      for (int c = 0; c < 3; ++c) {
        dv(c) = (at(k + 1, c) - at(k - 1, c)) * in.rate / 2;
        da(c) = (at(k + 1, c) - 2 * at(k, c) + at(k - 1, c)) * in.rate * in.rate;
      }
      preview_v.append(dv);
      preview_a.append(da);
    }
  }
  Vec3 pr = Vec3::Zero(), pv = Vec3::Zero(), pa = Vec3::Zero();
  auto reference = [&](double t) {
    const double x = std::min(t * in.rate, static_cast<double>(T - 1));
    const int k = std::clamp(static_cast<int>(std::floor(x + 1e-9)), 0, T - 1), k1 = std::min(k + 1, T - 1);
    const double s = std::clamp(x - k, 0.0, 1.0);
    qr = (1 - s) * row(*in.q, k) + s * row(*in.q, k1);
    Eigen::Vector4d q0 = row(*in.q, k).segment<4>(3), q1 = row(*in.q, k1).segment<4>(3);
    if (q0.dot(q1) < 0) q1 = -q1;
    qr.segment<4>(3) = ((1 - s) * q0 + s * q1).normalized();
    vr = (1 - s) * row(*in.v, k) + s * row(*in.v, k1);
    ar = (1 - s) * row(*in.a, k) + s * row(*in.a, k1);
    if (has_preview)
      for (int c = 0; c < 3; ++c) {
        pr(c) = (1 - s) * (*in.preview)(k, c) + s * (*in.preview)(k1, c);
        pv(c) = (1 - s) * preview_v(k, c) + s * preview_v(k1, c);
        pa(c) = (1 - s) * preview_a(k, c) + s * preview_a(k1, c);
      }
  };

  FilterOptions fo = opt.filter;
  fo.dt = period;
  fo.reference_torques = false;
  MracFilter filter(robot, fo);
  const VecX q_start = row(*in.q, 0), zero_v = VecX::Zero(model.nv);
  startAt(model, sim, q_start.data());
  filter.reset(q_start, zero_v);

  VecX q(model.nq), v(model.nv), tau(model.nj);
  double torque_use = 0;
  bool saturated = false;
  // One control step: the measured state into the filter, its torques held for the period.
  auto control = [&](const VecX& q_ref, const VecX& v_ref, const VecX& a_ref) -> const FilterStep& {
    getMjState(model, L, d, q, v);
    filter.setState(q, v);
    filter.setTorsoPreview(pr, pv, pa);  // zero without one (and while settling)
    const FilterStep& st = filter.step(q_ref, v_ref, a_ref);
    torque_use = 0;
    saturated = false;
    if (st.lost) return st;
    for (int j = 0; j < model.nj; ++j) {
      tau(j) = std::clamp(st.tau(model.jointV(j)), -effort(j), effort(j));
      saturated |= tau(j) != st.tau(model.jointV(j));
      if (model.effort_limit[j] > 0) torque_use = std::max(torque_use, std::abs(tau(j)) / model.effort_limit[j]);
      d->qfrc_applied[L.dof[j]] = tau(j);
    }
    return st;
  };

  // Settle: the filter holds the first reference state at rest while the contacts take the load.
  std::string stop_reason;
  const int settle_steps = static_cast<int>(std::round(so.settle * opt.control_rate));
  for (int n = 0; n < settle_steps && stop_reason.empty(); ++n) {
    const FilterStep& st = control(q_start, zero_v, zero_v);
    if (st.lost) {
      stop_reason = std::string("the filter gave up while settling (") + st.lost_reason + ")";
      out.filter_lost = true;
      out.lost_time = 0;
      out.lost_reason = st.lost_reason;
      res.fall_time = 0;
      break;
    }
    for (int i = 0; i < sim.nsub; ++i) mj_step(m, d);
  }

  StepMeter meter(sim, so, res, nullptr);  // both feet stand throughout (no stepping closed loop)
  double sq_track = 0;
  int n_track = 0;
  for (int n = 0; n < N && stop_reason.empty(); ++n) {
    const double t = n * period;
    reference(t);
    const FilterStep& st = control(qr, vr, ar);
    if (st.lost) {
      out.filter_lost = true;
      out.lost_time = t;
      out.lost_reason = st.lost_reason;
      stop_reason = std::string("the filter gave up (") + st.lost_reason + "); the closed loop stops there";
      res.fall_time = t;
      break;
    }
    F.zmp_reference.append(st.zmp_reference.p);
    F.zmp_commanded.append(st.zmp_commanded.p);
    F.zmp_output.append(st.zmp_output.p);
    F.output_distance.append(std::isfinite(st.output_distance) ? st.output_distance : NAN);
    F.mode.append(static_cast<double>(static_cast<int>(st.mode)));
    F.delta.append(st.delta);
    const double torso_err = (q.head<3>() - st.torso_modified.X.p).norm();
    F.torso_error.append(torso_err);
    out.max_torso_error = std::max(out.max_torso_error, torso_err);
    if (st.mode == FilterMode::Modifying) out.modified_time += period;
    F.tau.append(tau);
    S.torque_use.append(torque_use);
    res.max_torque_use = std::max(res.max_torque_use, torque_use);
    if (saturated) res.saturated_time += period;

    // Tracking: the upper-body joints against the reference (the legs follow the torso).
    double track = 0;
    for (int j = 0; j < model.nj; ++j) {
      if (leg[j]) continue;
      const double e = std::abs(q(model.jointQ(j)) - qr(model.jointQ(j)));
      track = std::max(track, e);
      sq_track += e * e;
      ++n_track;
    }
    const Mat3 R_ref = Eigen::Quaterniond(qr(3), qr(4), qr(5), qr(6)).toRotationMatrix();
    bool fell = false;
    for (int i = 0; i < sim.nsub; ++i) {
      mj_step1(m, d);
      if (i > 0) {
        mj_step2(m, d);
        continue;
      }
      meter.before();
      mj_step2(m, d);  // the contact forces that τ_n produces at the state the filter saw
      fell = meter.after(t, period, n, R_ref, qr(2), track);
      for (int s = 0; s < 2; ++s) F.lift[s].append(meter.stepLift(s));
      if (fell) break;
    }
    if (fell) break;
  }
  res.rms_tracking_error = n_track ? std::sqrt(sq_track / n_track) : 0.0;
  if (!std::isfinite(res.min_total_normal_force)) res.min_total_normal_force = 0;
  // Rows of the filter series beyond the measured ones (a fall inside a step) are dropped.
  const int rows = S.time.rows();
  for (Table* t : {&S.torque_use, &F.zmp_reference, &F.zmp_commanded, &F.zmp_output, &F.output_distance, &F.mode,
                   &F.delta, &F.torso_error, &F.lift[0], &F.lift[1], &F.tau})
    if (t->rows() > rows) t->data.resize(static_cast<size_t>(rows) * t->cols);

  const double weight = model.total_mass * -model.gravity.z();
  double z_ref_last = 0;
  if (res.steps > 0) {
    reference((res.steps - 1) * period);
    z_ref_last = qr(2);
  }
  judge(res, so, weight, z_ref_last, stop_reason);
  out.output_agreement = copAgreement(S, F.zmp_output);
  out.reference_agreement = copAgreement(S, F.zmp_reference);
  res.wall_seconds = seconds(wall0);
  return out;
}

}  // namespace mrac::verify
