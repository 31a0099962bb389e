// The MuJoCo export (export.hpp writeMujocoExport, docs/formats.md "mujoco"): qpos / qvel / qacc /
// qfrc_inverse in MuJoCo's conventions and joint order for the MJCF written beside.
//
// MuJoCo's free joint: qpos = [p_WB, quat_WB (w, x, y, z)], qvel = [ṗ_WB in world coordinates, ω_B in
// body coordinates]. Ours (docs/notation.md): v = [ω_B; v_B], both in body coordinates, and the base
// acceleration is d/dt of v (Featherstone's spatial acceleration). With R = R_WB:
//   qvel_lin = R v_B,  qvel_ang = ω_B;  qacc_lin = R (v̇_B + ω_B × v_B),  qacc_ang = ω̇_B;
//   the generalised force dual to qvel: qfrc_lin = R f_B, qfrc_ang = n_B (τ_ours = Tᵀ qfrc, qvel = T v).
// The same map as tests/mujoco_util.hpp, which checks it against MuJoCo.
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "mrac/configuration.hpp"
#include "mrac/formats/export.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/npz_writer.hpp"

namespace mrac::formats {

std::string exportMjcf(const RobotFiles& files) {
  MjcfOptions mo;
  mo.joint_limits = true;
  mo.floor = true;
  mo.soles = mjcfSoles(files.config);
  return writeMjcf(configuredDescription(files.urdf, files.config), mo);
}

std::vector<std::string> mjcfJointOrder(const std::string& mjcf) {
  // writeMjcf writes each joint as `<joint name="NAME" type="hinge|slide" ...` (names XML-escaped).
  std::vector<std::string> names;
  const std::string tag = "<joint name=\"";
  for (size_t at = mjcf.find(tag); at != std::string::npos; at = mjcf.find(tag, at + 1)) {
    const size_t b = at + tag.size(), e = mjcf.find('"', b);
    if (e == std::string::npos) break;
    std::string raw = mjcf.substr(b, e - b), name;
    for (size_t i = 0; i < raw.size(); ++i) {
      bool replaced = false;
      for (auto [ent, c] : {std::pair<const char*, char>{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}})
        if (raw.compare(i, std::strlen(ent), ent) == 0) {
          name += c;
          i += std::strlen(ent) - 1;
          replaced = true;
          break;
        }
      if (!replaced) name += raw[i];
    }
    names.push_back(name);
  }
  return names;
}

void writeMujocoExport(const std::string& npz_path, const std::string& mjcf_path, const std::string& mjcf,
                       const Model& model, const ExportMotion& m) {
  const std::vector<std::string> order = mjcfJointOrder(mjcf);
  // MuJoCo's joint k is our joint col[k].
  std::vector<int> col;
  std::set<std::string> seen;
  for (const auto& name : order) {
    const int j = model.jointIndex(name);
    if (j < 0 || !seen.insert(name).second)
      throw ModelError(mjcf_path + ": MJCF joint '" + name + "' is " + (j < 0 ? "not a joint of " : "twice in ") +
                       model.name);
    col.push_back(j);
  }
  if (static_cast<int>(col.size()) != model.nj || m.q.cols != model.nq)
    throw ModelError(mjcf_path + ": the MJCF has " + std::to_string(col.size()) + " joints, " + model.name + " " +
                     std::to_string(model.nj));
  const size_t T = static_cast<size_t>(m.frames()), nj = col.size();
  std::vector<double> qpos, qvel, qacc, qfrc;
  qpos.reserve((7 + nj) * T);
  qvel.reserve((6 + nj) * T);
  qacc.reserve((6 + nj) * T);
  qfrc.reserve((6 + nj) * T);
  for (size_t k = 0; k < T; ++k) {
    const int r = static_cast<int>(k);
    const auto q = m.q[r];
    const auto v = m.v[r];
    const auto a = m.a[r];
    const auto tau = m.tau[r];
    const Mat3 R = basePose(q).R;
    const Vec3 w = v.head<3>(), vb = v.segment<3>(3);
    const Vec3 lin = R * vb, acc = R * (a.segment<3>(3) + w.cross(vb)), f = R * tau.segment<3>(3);
    for (int i = 0; i < 7; ++i) qpos.push_back(q(i));
    qvel.insert(qvel.end(), {lin.x(), lin.y(), lin.z(), w.x(), w.y(), w.z()});
    qacc.insert(qacc.end(), {acc.x(), acc.y(), acc.z(), a(0), a(1), a(2)});
    qfrc.insert(qfrc.end(), {f.x(), f.y(), f.z(), tau(0), tau(1), tau(2)});
    for (int j : col) {
      qpos.push_back(q(model.jointQ(j)));
      qvel.push_back(v(model.jointV(j)));
      qacc.push_back(a(model.jointV(j)));
      qfrc.push_back(tau(model.jointV(j)));
    }
  }
  NpzWriter z;
  z.add("qpos", {T, 7 + nj}, qpos.data());
  z.add("qvel", {T, 6 + nj}, qvel.data());
  z.add("qacc", {T, 6 + nj}, qacc.data());
  z.add("qfrc_inverse", {T, 6 + nj}, qfrc.data());
  z.add("time", {T}, m.time.data.data());
  z.addScalar("fps", m.fps);
  z.addStrings("joint_names", order);
  z.addStrings("mjcf", {std::filesystem::path(mjcf_path).filename().string()});
  z.addScalar("clip_start", m.clip_start);
  z.addScalar("usable_until", m.usable_until);
  z.addScalar("clip_end", m.clip_end);
  writeFileAtomic(mjcf_path, mjcf);
  z.write(npz_path);
}

}  // namespace mrac::formats
