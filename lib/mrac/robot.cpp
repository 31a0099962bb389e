#include "mrac/robot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "mrac/configuration.hpp"
#include "mrac/data.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

int Robot::taskFrame(const std::string& landmark) const {
  for (const auto& [name, id] : task_frames)
    if (name == landmark) return id;
  return -1;
}

namespace {
[[noreturn]] void fail(const RobotConfig& c, const std::string& field, const std::string& what) {
  throw ConfigError(c.source + ": " + field + ": " + what);
}
}  // namespace

Robot buildRobot(ModelDescription desc, const RobotConfig& cfg) {
  for (const auto& f : cfg.extra_frames) desc.frames.push_back(f);
  if (!cfg.base_link.empty()) desc.root = cfg.base_link;
  if (!cfg.name.empty()) desc.name = cfg.name;
  Robot r;
  r.model = compileModel(desc);
  r.config = cfg;
  const Model& m = r.model;

  auto frame = [&](const std::string& field, const std::string& name) {
    if (name.empty()) fail(cfg, field, "missing");
    const int id = m.frameId(name);
    if (id < 0) fail(cfg, field, "frame '" + name + "' is not a link of " + m.source + " nor an extra frame");
    return id;
  };
  const char* side_name[2] = {"feet.right", "feet.left"};
  for (int s = 0; s < 2; ++s) {
    const FootConfig& fc = cfg.feet[s];
    const std::string f = side_name[s];
    ResolvedFoot& rf = r.feet[s];
    rf.link_frame = frame(f + ".link", fc.link);
    rf.body = m.frames[rf.link_frame].body;
    rf.ankle_frame = frame(f + ".ankle_frame", fc.ankle_frame);
    rf.sole_frame = frame(f + ".sole_frame", fc.sole_frame);
    if (fc.sole_polygon.size() < 3) fail(cfg, f + ".sole_polygon", "needs at least 3 vertices");
    double area2 = 0;
    for (size_t k = 0; k < fc.sole_polygon.size(); ++k) {
      const auto& a = fc.sole_polygon[k];
      const auto& b = fc.sole_polygon[(k + 1) % fc.sole_polygon.size()];
      area2 += a.x() * b.y() - a.y() * b.x();
    }
    if (area2 <= 0) fail(cfg, f + ".sole_polygon", "vertices must be counter-clockwise with positive area");
    if (fc.leg_joints.empty()) fail(cfg, f + ".leg_joints", "missing");
    for (const auto& jn : fc.leg_joints) {
      const int j = m.jointIndex(jn);
      if (j < 0) fail(cfg, f + ".leg_joints", "joint '" + jn + "' is not a moving joint of the model");
      rf.leg_joints.push_back(j);
    }
    // The leg joints must all lie on the path from the base to the foot.
    for (int j : rf.leg_joints) {
      bool on_path = false;
      for (int b = rf.body; b > 0; b = m.parent[b]) on_path |= (b == m.bodyOfJoint(j));
      if (!on_path)
        fail(cfg, f + ".leg_joints", "joint '" + m.joint_name[m.bodyOfJoint(j)] + "' does not move the foot");
    }
  }
  for (const auto& [landmark, fname] : cfg.task_frames)
    r.task_frames.emplace_back(landmark, frame("task_frames." + landmark, fname));

  r.ik_locked.assign(m.nj, 0);
  for (size_t k = 0; k < cfg.ik_locked_joints.size(); ++k) {
    const std::string& jn = cfg.ik_locked_joints[k];
    const std::string field = "ik_locked_joints[" + std::to_string(k) + "]";
    const int j = m.jointIndex(jn);
    if (j < 0) fail(cfg, field, "joint '" + jn + "' is not a moving joint of the model");
    for (const ResolvedFoot& f : r.feet)
      if (std::find(f.leg_joints.begin(), f.leg_joints.end(), j) != f.leg_joints.end())
        fail(cfg, field,
             "joint '" + jn + "' is a leg joint (the legs follow the torso; only upper-body joints can be locked)");
    r.ik_locked[static_cast<size_t>(j)] = 1;
  }
  VecX q = neutralConfiguration(m);
  for (const auto& [jn, angle] : cfg.standing_posture) {
    const int j = m.jointIndex(jn);
    if (j < 0) fail(cfg, "standing_posture." + jn, "not a moving joint of the model");
    if (m.bounded[j] && (angle < m.lower[j] || angle > m.upper[j]))
      fail(cfg, "standing_posture." + jn, "angle " + std::to_string(angle) + " is outside the joint limits");
    q(m.jointQ(j)) = angle;
  }
  {
    // Put the soles on z = 0, centred on the origin, the base upright.
    Data d(m);
    forwardKinematics(m, d, q);
    const Pose sr = framePlacement(m, d, r.feet[0].sole_frame), sl = framePlacement(m, d, r.feet[1].sole_frame);
    const Vec3 mid = 0.5 * (sr.p + sl.p);
    q(0) = -mid.x();
    q(1) = -mid.y();
    q(2) = -std::min(sr.p.z(), sl.p.z());
  }
  r.standing_q = q;

  // The knee and the hip of each leg (retargeting scales the legs from them, the IK keeps the knee bent).
  {
    Data d(m);
    forwardKinematics(m, d, q);
    for (int s = 0; s < 2; ++s) {
      ResolvedFoot& f = r.feet[s];
      const int n = static_cast<int>(f.leg_joints.size());
      f.knee = n / 2;
      for (int k = 0; k < n; ++k) {
        std::string jn = m.joint_name[m.bodyOfJoint(f.leg_joints[k])];
        std::transform(jn.begin(), jn.end(), jn.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (jn.find("knee") != std::string::npos) {
          f.knee = k;
          break;
        }
      }
      // The hip: of the joints before the knee, the one whose axis is the most lateral standing (the hip
      // pitch), the last on a tie. Joint orders differ: yaw, roll, pitch (ASIMO, H1, TALOS) puts it just
      // before the knee; pitch, roll, yaw (Unitree G1) first, where the joint before the knee (the hip
      // yaw) sits 12 cm down the thigh.
      f.hip = f.knee > 0 ? f.knee - 1 : 0;
      double lateral = -1;
      for (int k = 0; k < f.knee; ++k) {
        const double a = std::abs(d.oMi[m.bodyOfJoint(f.leg_joints[k])].R.col(2).y());
        if (a >= lateral - 1e-9) lateral = a, f.hip = k;
      }
    }
  }
  r.velocity_bound.resize(m.nj);
  for (int j = 0; j < m.nj; ++j)
    r.velocity_bound[j] = std::isfinite(m.velocity_limit[j]) ? m.velocity_limit[j] : kFallbackVelocityLimit;

  std::set<std::pair<int, int>> ignore;
  for (const auto& c : cfg.capsules) {
    ResolvedCapsule rc;
    rc.frame = frame("collision_capsules[" + c.link + "].link", c.link);
    rc.body = m.frames[rc.frame].body;
    if (!(c.radius > 0)) fail(cfg, "collision_capsules[" + c.link + "].radius", "must be positive");
    rc.p0_B = m.frames[rc.frame].placement.act(c.p0);
    rc.p1_B = m.frames[rc.frame].placement.act(c.p1);
    rc.radius = c.radius;
    r.capsules.push_back(rc);
  }
  for (const auto& [a, b] : cfg.collision_ignore) {
    const int fa = frame("collision_ignore", a), fb = frame("collision_ignore", b);
    ignore.insert({m.frames[fa].body, m.frames[fb].body});
    ignore.insert({m.frames[fb].body, m.frames[fa].body});
  }
  for (size_t i = 0; i < r.capsules.size(); ++i)
    for (size_t k = i + 1; k < r.capsules.size(); ++k) {
      const int bi = r.capsules[i].body, bk = r.capsules[k].body;
      if (bi == bk || m.parent[bi] == bk || m.parent[bk] == bi || ignore.count({bi, bk})) continue;
      r.capsule_pairs.emplace_back(static_cast<int>(i), static_cast<int>(k));
    }

  r.ub_kp = VecX::Constant(m.nj, cfg.upper_body_kp);
  r.ub_kv = VecX::Constant(m.nj, cfg.upper_body_kv);
  for (const auto& [jn, g] : cfg.upper_body_joint_gains) {
    const int j = m.jointIndex(jn);
    if (j < 0) fail(cfg, "gains.upper_body." + jn, "not a moving joint of the model");
    r.ub_kp(j) = g.first;
    r.ub_kv(j) = g.second;
  }
  return r;
}

double robotSupportMargin(const RobotConfig& config) {
  if (config.support_margin_fraction <= 0) return kDefaultSupportMargin;
  double length = INFINITY;
  for (const FootConfig& f : config.feet) {
    if (f.sole_polygon.empty()) continue;
    double lo = INFINITY, hi = -INFINITY;
    for (const Eigen::Vector2d& v : f.sole_polygon) {
      lo = std::min(lo, v.x());
      hi = std::max(hi, v.x());
    }
    length = std::min(length, hi - lo);
  }
  return std::isfinite(length) ? config.support_margin_fraction * length : kDefaultSupportMargin;
}

}  // namespace mrac
