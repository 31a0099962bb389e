// The GMR-style .npz export (export.hpp writeGmrNpz, docs/formats.md "npz").
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "mrac/formats/export.hpp"
#include "mrac/formats/npz_writer.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::formats {

namespace {

void putQuatXyzw(std::vector<double>& out, const Mat3& R) {
  Eigen::Quaterniond Q(R);
  Q.normalize();
  if (Q.w() < 0) Q.coeffs() *= -1.0;
  out.insert(out.end(), {Q.x(), Q.y(), Q.z(), Q.w()});
}

}  // namespace

void writeGmrNpz(const std::string& path, const Robot& robot, const ExportMotion& m) {
  const Model& model = robot.model;
  const size_t T = static_cast<size_t>(m.frames());
  const size_t nj = m.joint_names.size();
  if (static_cast<int>(nj) != model.nj || m.q.cols != model.nq)
    throw std::invalid_argument(path + ": the motion has " + std::to_string(nj) + " joints, the robot " +
                                std::to_string(model.nj));
  // The bodies: the robot's URDF links (the model's first frames; the config's extra frames follow).
  const size_t links = model.frames.size() - robot.config.extra_frames.size();
  std::vector<std::string> body_names;
  for (size_t b = 0; b < links; ++b) body_names.push_back(model.frames[b].name);
  const size_t B = links;

  std::vector<double> root_pos, root_rot, dof_pos, joint_vel, lin_vel, ang_vel, body_pos, body_rot;
  root_pos.reserve(3 * T);
  root_rot.reserve(4 * T);
  dof_pos.reserve(nj * T);
  joint_vel.reserve(nj * T);
  body_pos.reserve(3 * B * T);
  body_rot.reserve(4 * B * T);
  Data data(model);
  for (size_t k = 0; k < T; ++k) {
    const auto q = m.q[static_cast<int>(k)];
    const auto v = m.v[static_cast<int>(k)];
    forwardKinematics(model, data, q);
    const Pose X_WB = data.oMi[0];
    root_pos.insert(root_pos.end(), {q(0), q(1), q(2)});
    root_rot.insert(root_rot.end(), {q(4), q(5), q(6), q(3)});  // w x y z → x y z w
    for (size_t j = 0; j < nj; ++j) {
      dof_pos.push_back(q(7 + static_cast<int>(j)));
      joint_vel.push_back(v(6 + static_cast<int>(j)));
    }
    const Vec3 w = X_WB.R * v.head<3>(), lin = X_WB.R * v.segment<3>(3);
    ang_vel.insert(ang_vel.end(), {w.x(), w.y(), w.z()});
    lin_vel.insert(lin_vel.end(), {lin.x(), lin.y(), lin.z()});
    for (size_t b = 0; b < B; ++b) {
      const Pose X_WF = framePlacement(model, data, static_cast<int>(b));
      const Vec3 p = X_WB.R.transpose() * (X_WF.p - X_WB.p);
      body_pos.insert(body_pos.end(), {p.x(), p.y(), p.z()});
      putQuatXyzw(body_rot, X_WB.R.transpose() * X_WF.R);
    }
  }
  nlohmann::json meta = {{"writer", std::string("mrac ") + MRAC_VERSION},
                         {"robot", model.name},
                         {"source_rate", m.source_rate},
                         {"fps", m.fps},
                         {"lead_in", m.lead_in},
                         {"stopped", m.stopped},
                         {"clip_only", m.clip_only},
                         {"root_rot", "quaternion x y z w, world frame (z up)"},
                         {"local_body_pos", "m, body origins in the root (base link) frame"},
                         {"local_body_rot", "quaternion x y z w of each body in the root frame"},
                         {"root_lin_vel", "m/s, base origin, world frame"},
                         {"root_ang_vel", "rad/s, world frame"},
                         {"units", "m, rad, s; prismatic joints m"}};
  NpzWriter z;
  z.addScalar("fps", m.fps);
  z.add("root_pos", {T, 3}, root_pos.data());
  z.add("root_rot", {T, 4}, root_rot.data());
  z.add("dof_pos", {T, nj}, dof_pos.data());
  z.addStrings("dof_names", m.joint_names);
  z.add("local_body_pos", {T, B, 3}, body_pos.data());
  z.add("local_body_rot", {T, B, 4}, body_rot.data());
  z.addStrings("link_body_list", body_names);
  z.add("joint_vel", {T, nj}, joint_vel.data());
  z.add("root_lin_vel", {T, 3}, lin_vel.data());
  z.add("root_ang_vel", {T, 3}, ang_vel.data());
  z.add("time", {T}, m.time.data.data());
  z.addScalar("clip_start", m.clip_start);
  z.addScalar("usable_until", m.usable_until);
  z.addScalar("clip_end", m.clip_end);
  z.addStrings("meta", {meta.dump()});
  z.write(path);
}

}  // namespace mrac::formats
