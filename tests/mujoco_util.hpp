// MuJoCo as the independent oracle (tests and benchmarks only): loading the MJCF that
// formats::writeMjcf wrote, and mapping states and results between the two conventions.
//
// MuJoCo's free joint: qpos = [p_WB, quat_WB (w, x, y, z)], qvel = [ṗ_WB in WORLD coordinates,
// ω_B in BODY coordinates], qacc its time derivative. Ours: v = [ω_B; v_B] (body coordinates),
// base acceleration = d/dt of v (body coordinates). So, with R = R_WB:
//   qvel_lin = R v_B,                 qvel_ang = ω_B
//   qacc_lin = R (v̇_B + ω_B × v_B),   qacc_ang = ω̇_B
//   qvel = T v  ⇒  τ_ours = Tᵀ τ_mj  (τ_lin = Rᵀ τ_mj,lin, τ_ang = τ_mj,ang),  M_ours = Tᵀ M_mj T.
// Joint dofs are matched by joint name, bodies by URDF link name, extra frames by site name.
#pragma once

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrac/configuration.hpp"
#include "mrac/model.hpp"

namespace mrac::test {

struct MjDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDeleter>;

/// Compiles MJCF text with MuJoCo through its virtual file system. Throws with MuJoCo's message.
inline MjModelPtr loadMjcf(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "mrac_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo VFS: cannot make the model file");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("MuJoCo rejected the MJCF: ") + error);
  return MjModelPtr(m);
}

/// Where each of our coordinates, bodies and frames lives in the MuJoCo model.
struct MjMap {
  int root_body = -1, root_qpos = -1, root_dof = -1;
  std::vector<int> qpos_of_joint, dof_of_joint;  // per actuated joint j
  std::vector<int> body_of_frame;  // MuJoCo body of each frame that is a link, else -1
  std::vector<int> site_of_frame;  // MuJoCo site of each extra frame, else -1
};

inline MjMap mapModels(const Model& model, const mjModel* m) {
  MjMap map;
  map.root_body = mj_name2id(m, mjOBJ_BODY, model.body_name[0].c_str());
  const int root_joint = mj_name2id(m, mjOBJ_JOINT, "root");
  if (map.root_body < 0 || root_joint < 0 || m->jnt_type[root_joint] != mjJNT_FREE)
    throw std::runtime_error("MuJoCo model: no free joint 'root' on body '" + model.body_name[0] + "'");
  if (m->nv != model.nv || m->nq != model.nq)
    throw std::runtime_error("MuJoCo model: nq/nv " + std::to_string(m->nq) + "/" + std::to_string(m->nv) + ", ours " +
                             std::to_string(model.nq) + "/" + std::to_string(model.nv));
  map.root_qpos = m->jnt_qposadr[root_joint];
  map.root_dof = m->jnt_dofadr[root_joint];
  for (int j = 0; j < model.nj; ++j) {
    const std::string& name = model.joint_name[model.bodyOfJoint(j)];
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo model: no joint '" + name + "'");
    map.qpos_of_joint.push_back(m->jnt_qposadr[id]);
    map.dof_of_joint.push_back(m->jnt_dofadr[id]);
  }
  for (const Frame& f : model.frames) {
    map.body_of_frame.push_back(mj_name2id(m, mjOBJ_BODY, f.name.c_str()));
    map.site_of_frame.push_back(mj_name2id(m, mjOBJ_SITE, f.name.c_str()));
  }
  return map;
}

/// Writes our (q, v, a) as MuJoCo's qpos, qvel, qacc.
inline void setMujocoState(const Model& model, const MjMap& map, const mjModel* m, mjData* d,
                           const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v,
                           const Eigen::Ref<const VecX>& a) {
  const Mat3 R = basePose(q).R;
  const Vec3 w = v.head<3>(), vb = v.segment<3>(3);
  const Vec3 lin = R * vb;
  const Vec3 acc = R * (a.segment<3>(3) + w.cross(vb));
  for (int k = 0; k < 7; ++k) d->qpos[map.root_qpos + k] = q(k);
  for (int k = 0; k < 3; ++k) {
    d->qvel[map.root_dof + k] = lin(k);
    d->qvel[map.root_dof + 3 + k] = w(k);
    d->qacc[map.root_dof + k] = acc(k);
    d->qacc[map.root_dof + 3 + k] = a(k);
  }
  for (int j = 0; j < model.nj; ++j) {
    d->qpos[map.qpos_of_joint[j]] = q(7 + j);
    d->qvel[map.dof_of_joint[j]] = v(6 + j);
    d->qacc[map.dof_of_joint[j]] = a(6 + j);
  }
}

/// T (nv x nv): MuJoCo's qvel = T v for our v at configuration q.
inline MatX velocityMap(const Model& model, const MjMap& map, const Eigen::Ref<const VecX>& q) {
  MatX T = MatX::Zero(model.nv, model.nv);
  T.block<3, 3>(map.root_dof, 3) = basePose(q).R;
  T.block<3, 3>(map.root_dof + 3, 0) = Mat3::Identity();
  for (int j = 0; j < model.nj; ++j) T(map.dof_of_joint[j], 6 + j) = 1.0;
  return T;
}

/// Our generalised force from MuJoCo's (nv entries): τ_ours = Tᵀ τ_mj.
inline VecX forceFromMujoco(const Model& model, const MjMap& map, const Eigen::Ref<const VecX>& q, const mjtNum* f) {
  return velocityMap(model, map, q).transpose() * Eigen::Map<const VecX>(f, model.nv);
}

/// Our mass matrix from MuJoCo's (d->qM after mj_crb): M_ours = Tᵀ M_mj T.
inline MatX massMatrixFromMujoco(const Model& model, const MjMap& map, const Eigen::Ref<const VecX>& q,
                                 const mjModel* m, const mjData* d) {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(m->nv, m->nv);
  mj_fullM(m, full.data(), d->qM);
  const MatX T = velocityMap(model, map, q);
  return T.transpose() * full * T;
}

/// The placement of a MuJoCo body (xpos, xquat) or site (site_xpos, site_xmat) in the world.
inline Pose mujocoBodyPose(const mjData* d, int body) {
  const mjtNum* q = d->xquat + 4 * body;
  return Pose(quatToRot(q[0], q[1], q[2], q[3]), Vec3(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]));
}
inline Pose mujocoSitePose(const mjData* d, int site) {
  Pose X;
  for (int r = 0; r < 3; ++r) {
    X.p(r) = d->site_xpos[3 * site + r];
    for (int c = 0; c < 3; ++c) X.R(r, c) = d->site_xmat[9 * site + 3 * r + c];
  }
  return X;
}

}  // namespace mrac::test
