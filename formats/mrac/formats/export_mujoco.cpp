// The MuJoCo export (export.hpp writeMujocoExport, docs/formats.md "mujoco"): qpos / qvel / qacc /
// qfrc_actuator in MuJoCo's conventions and joint order for the MJCF written beside.
//
// MuJoCo's free joint: qpos = [p_WB, quat_WB (w, x, y, z)], qvel = [ṗ_WB in world coordinates, ω_B in
// body coordinates]. Ours (docs/notation.md): v = [ω_B; v_B], both in body coordinates, and the base
// acceleration is d/dt of v (Featherstone's spatial acceleration). With R = R_WB:
//   qvel_lin = R v_B,  qvel_ang = ω_B;  qacc_lin = R (v̇_B + ω_B × v_B),  qacc_ang = ω̇_B;
//   the generalised force dual to qvel: qfrc_lin = R f_B, qfrc_ang = n_B (τ_ours = Tᵀ qfrc, qvel = T v).
// The same map as tests/mujoco_util.hpp, which checks it against MuJoCo.
#include <cctype>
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

namespace {

std::string unescape(const std::string& raw) {
  std::string out;
  for (size_t i = 0; i < raw.size(); ++i) {
    bool replaced = false;
    for (auto [ent, c] :
         {std::pair<const char*, char>{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}})
      if (raw.compare(i, std::strlen(ent), ent) == 0) {
        out += c;
        i += std::strlen(ent) - 1;
        replaced = true;
        break;
      }
    if (!replaced) out += raw[i];
  }
  return out;
}

// Attribute `key` of the start tag `tag` (its text between '<' and '>'), "" when absent.
std::string attribute(const std::string& tag, const std::string& key) {
  for (size_t at = tag.find(key); at != std::string::npos; at = tag.find(key, at + 1)) {
    if (at == 0 || !std::isspace(static_cast<unsigned char>(tag[at - 1]))) continue;
    size_t k = at + key.size();
    while (k < tag.size() && std::isspace(static_cast<unsigned char>(tag[k]))) ++k;
    if (k >= tag.size() || tag[k] != '=') continue;
    ++k;
    while (k < tag.size() && std::isspace(static_cast<unsigned char>(tag[k]))) ++k;
    if (k >= tag.size() || (tag[k] != '"' && tag[k] != '\'')) continue;
    const size_t e = tag.find(tag[k], k + 1);
    if (e == std::string::npos) return "";
    return unescape(tag.substr(k + 1, e - k - 1));
  }
  return "";
}

}  // namespace

std::vector<MjcfJoint> mjcfJoints(const std::string& mjcf, const std::string& source) {
  auto fail = [&](const std::string& what) { throw ModelError(source + ": MJCF: " + what); };
  std::vector<MjcfJoint> joints;
  std::vector<std::string> bodies;  // the open <body> elements
  bool in_world = false, seen_world = false;
  for (size_t at = mjcf.find('<'); at != std::string::npos; at = mjcf.find('<', at + 1)) {
    if (mjcf.compare(at, 4, "<!--") == 0) {
      at = mjcf.find("-->", at);
      if (at == std::string::npos) fail("a comment is not closed");
      continue;
    }
    const size_t end = mjcf.find('>', at);
    if (end == std::string::npos) fail("a tag is not closed");
    const std::string tag = mjcf.substr(at + 1, end - at - 1);
    const bool closing = !tag.empty() && tag[0] == '/', empty = !tag.empty() && tag.back() == '/';
    size_t n = closing ? 1 : 0;
    while (n < tag.size() && !std::isspace(static_cast<unsigned char>(tag[n])) && tag[n] != '/') ++n;
    const std::string name = tag.substr(closing ? 1 : 0, n - (closing ? 1 : 0));
    at = end;
    if (name == "worldbody") {
      if (closing)
        in_world = false;
      else if (!empty)
        in_world = seen_world = true;
      continue;
    }
    if (!in_world) continue;
    if (name == "include") fail("<include> inside <worldbody> is not followed: pass the MJCF with the file included");
    if (name == "body") {
      if (closing) {
        if (bodies.empty()) fail("</body> without <body>");
        bodies.pop_back();
      } else if (!empty) {
        bodies.push_back(attribute(tag, "name"));
      }
      continue;
    }
    if (closing || (name != "joint" && name != "freejoint")) continue;
    MjcfJoint j;
    j.name = attribute(tag, "name");
    j.type = name == "freejoint" ? "free" : attribute(tag, "type");
    if (j.type.empty()) j.type = "hinge";
    j.body = bodies.empty() ? std::string() : bodies.back();
    if (j.type == "ball") fail("joint '" + j.name + "' is a ball joint: mrac's robots have 1-DoF joints");
    if (j.type != "free" && j.type != "hinge" && j.type != "slide")
      fail("joint '" + j.name + "' has type '" + j.type + "'");
    if (bodies.empty()) fail("joint '" + j.name + "' is not inside a <body>");
    joints.push_back(j);
  }
  if (!seen_world) fail("no <worldbody>");
  return joints;
}

std::vector<int> mjcfJointMap(const std::vector<MjcfJoint>& joints, const Model& model, const std::string& source) {
  auto fail = [&](const std::string& what) { throw ModelError(source + ": MJCF: " + what); };
  if (joints.empty() || joints[0].type != "free")
    fail("the first joint is not a free joint (mrac exports a floating base)");
  if (joints[0].body != model.body_name[0])
    fail("the free joint is on body '" + joints[0].body + "', " + model.name + "'s base link is '" +
         model.body_name[0] + "'");
  std::vector<int> col;
  std::vector<bool> used(static_cast<size_t>(model.nj), false);
  const std::string suffix = "_joint";
  for (size_t k = 1; k < joints.size(); ++k) {
    const std::string& n = joints[k].name;
    if (joints[k].type == "free") fail("joint '" + n + "': a second free joint");
    int j = model.jointIndex(n);
    if (j < 0) j = model.jointIndex(n + suffix);
    if (j < 0 && n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
      j = model.jointIndex(n.substr(0, n.size() - suffix.size()));
    if (j < 0) fail("joint '" + n + "' is not a joint of " + model.name + " (nor with '_joint' added or removed)");
    if (used[static_cast<size_t>(j)])
      fail("joints '" + n + "' and an earlier one are both " + model.name + "'s '" +
           model.joint_name[model.bodyOfJoint(j)] + "'");
    used[static_cast<size_t>(j)] = true;
    col.push_back(j);
  }
  std::string missing;
  for (int j = 0; j < model.nj; ++j)
    if (!used[static_cast<size_t>(j)])
      missing += (missing.empty() ? "" : ", ") + model.joint_name[model.bodyOfJoint(j)];
  if (!missing.empty()) fail("has no joint for " + model.name + "'s " + missing);
  return col;
}

void writeMujocoExport(const std::string& npz_path, const std::string& mjcf_path, const std::string& mjcf,
                       const Model& model, const ExportMotion& m, bool write_mjcf) {
  const std::vector<MjcfJoint> joints = mjcfJoints(mjcf, mjcf_path);
  const std::vector<int> col = mjcfJointMap(joints, model, mjcf_path);
  if (m.q.cols != model.nq) throw ModelError(npz_path + ": the motion is not of " + model.name);
  std::vector<std::string> order, ours;
  for (size_t k = 0; k < col.size(); ++k) {
    order.push_back(joints[k + 1].name);
    ours.push_back(model.joint_name[model.bodyOfJoint(col[k])]);
  }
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
  z.add("qfrc_actuator", {T, 6 + nj}, qfrc.data());
  z.add("time", {T}, m.time.data.data());
  z.addScalar("fps", m.fps);
  z.addStrings("joint_names", order);
  z.addStrings("model_joint_names", ours);
  z.addStrings("mjcf", {std::filesystem::path(mjcf_path).filename().string()});
  z.addScalar("clip_start", m.clip_start);
  z.addScalar("usable_until", m.usable_until);
  z.addScalar("clip_end", m.clip_end);
  if (write_mjcf) writeFileAtomic(mjcf_path, mjcf);
  z.write(npz_path);
}

}  // namespace mrac::formats
