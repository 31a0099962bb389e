#include "mrac/formats/robot_loader.hpp"

#include "mrac/formats/regular_file.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/formats/json_error_line.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "mrac/mocap/landmarks.hpp"

namespace mrac::formats {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Reader {
  const std::string& source;
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw ConfigError(source + ": " + field + ": " + what);
  }
  const json& need(const json& obj, const char* key, const std::string& field) const {
    if (!obj.is_object() || !obj.contains(key)) fail(field, "missing");
    return obj.at(key);
  }
  std::string str(const json& j, const std::string& field) const {
    if (!j.is_string()) fail(field, "expected a string, got " + std::string(j.type_name()));
    return j.get<std::string>();
  }
  double num(const json& j, const std::string& field) const {
    if (!j.is_number()) fail(field, "expected a number, got " + std::string(j.type_name()));
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(field, "not finite");
    return x;
  }
  Vec3 vec3(const json& j, const std::string& field) const {
    if (!j.is_array() || j.size() != 3) fail(field, "expected an array of 3 numbers");
    return Vec3(num(j[0], field + "[0]"), num(j[1], field + "[1]"), num(j[2], field + "[2]"));
  }
  Vec6 vec6(const json& j, const std::string& field) const {
    Vec6 v;
    if (j.is_number()) return Vec6::Constant(num(j, field));
    if (!j.is_array() || j.size() != 6) fail(field, "expected a number or an array of 6 numbers");
    for (int k = 0; k < 6; ++k) v(k) = num(j[k], field + "[" + std::to_string(k) + "]");
    return v;
  }
};

}  // namespace

RobotConfig parseRobotConfig(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(source + ": line " + std::to_string(jsonErrorLine(text, e.byte, e.what())) + ": malformed JSON: " + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number beyond double (1e999)
    throw ConfigError(source + ": line " + std::to_string(jsonErrorLine(text, 0, e.what())) + ": malformed JSON: " + e.what());
  }
  const Reader r{source};
  if (!root.is_object()) r.fail("(top level)", "expected a JSON object");
  RobotConfig c;
  c.source = source;
  c.name = root.contains("name") ? r.str(root["name"], "name") : std::string();
  c.urdf = r.str(r.need(root, "urdf", "urdf"), "urdf");
  c.base_link = r.str(r.need(root, "base_link", "base_link"), "base_link");
  if (root.contains("extra_frames")) {
    const json& ef = root["extra_frames"];
    if (!ef.is_object()) r.fail("extra_frames", "expected an object of frames");
    for (const auto& [name, f] : ef.items()) {
      const std::string fld = "extra_frames." + name;
      FrameDescription fd;
      fd.name = name;
      fd.parent = r.str(r.need(f, "parent", fld + ".parent"), fld + ".parent");
      const Vec3 xyz = f.contains("xyz") ? r.vec3(f["xyz"], fld + ".xyz") : Vec3::Zero();
      const Vec3 rpy = f.contains("rpy") ? r.vec3(f["rpy"], fld + ".rpy") : Vec3::Zero();
      fd.placement = Pose(rpyToRot(rpy), xyz);
      c.extra_frames.push_back(fd);
    }
  }
  const json& feet = r.need(root, "feet", "feet");
  const char* sides[2] = {"right", "left"};
  for (int s = 0; s < 2; ++s) {
    const std::string fld = std::string("feet.") + sides[s];
    const json& f = r.need(feet, sides[s], fld);
    FootConfig& fc = c.feet[s];
    fc.link = r.str(r.need(f, "link", fld + ".link"), fld + ".link");
    fc.ankle_frame = r.str(r.need(f, "ankle_frame", fld + ".ankle_frame"), fld + ".ankle_frame");
    fc.sole_frame = r.str(r.need(f, "sole_frame", fld + ".sole_frame"), fld + ".sole_frame");
    const json& poly = r.need(f, "sole_polygon", fld + ".sole_polygon");
    if (!poly.is_array()) r.fail(fld + ".sole_polygon", "expected an array of [x, y] vertices");
    for (size_t k = 0; k < poly.size(); ++k) {
      const std::string vf = fld + ".sole_polygon[" + std::to_string(k) + "]";
      if (!poly[k].is_array() || poly[k].size() != 2) r.fail(vf, "expected [x, y]");
      fc.sole_polygon.emplace_back(r.num(poly[k][0], vf), r.num(poly[k][1], vf));
    }
    const json& legs = r.need(f, "leg_joints", fld + ".leg_joints");
    if (!legs.is_array()) r.fail(fld + ".leg_joints", "expected an array of joint names");
    for (const auto& j : legs) fc.leg_joints.push_back(r.str(j, fld + ".leg_joints"));
  }
  if (root.contains("task_frames")) {
    if (!root["task_frames"].is_object()) r.fail("task_frames", "expected an object landmark → frame");
    for (const auto& [k, v] : root["task_frames"].items()) c.task_frames.emplace_back(k, r.str(v, "task_frames." + k));
  }
  if (root.contains("landmark_map")) {
    if (!root["landmark_map"].is_object()) r.fail("landmark_map", "expected an object landmark → mocap joint name");
    for (const auto& [k, v] : root["landmark_map"].items()) {
      bool known = false;
      for (int l = 0; l < kLandmarkCount; ++l) known |= (k == landmarkName(static_cast<Landmark>(l)));
      if (!known) r.fail("landmark_map." + k, "not a landmark (pelvis, chest, head, r_shoulder, r_elbow, r_hand, l_..., r_hip, r_knee, r_ankle, l_...)");
      c.landmark_map.emplace_back(k, r.str(v, "landmark_map." + k));
    }
  }
  if (root.contains("standing_posture")) {
    if (!root["standing_posture"].is_object()) r.fail("standing_posture", "expected an object joint → angle");
    for (const auto& [k, v] : root["standing_posture"].items())
      c.standing_posture.emplace_back(k, r.num(v, "standing_posture." + k));
  }
  if (root.contains("collision_capsules")) {
    const json& caps = root["collision_capsules"];
    if (!caps.is_array()) r.fail("collision_capsules", "expected an array");
    for (size_t k = 0; k < caps.size(); ++k) {
      const std::string fld = "collision_capsules[" + std::to_string(k) + "]";
      Capsule cap;
      cap.link = r.str(r.need(caps[k], "link", fld + ".link"), fld + ".link");
      cap.p0 = r.vec3(r.need(caps[k], "p0", fld + ".p0"), fld + ".p0");
      cap.p1 = r.vec3(r.need(caps[k], "p1", fld + ".p1"), fld + ".p1");
      cap.radius = r.num(r.need(caps[k], "radius", fld + ".radius"), fld + ".radius");
      c.capsules.push_back(cap);
    }
  }
  if (root.contains("collision_ignore")) {
    const json& ig = root["collision_ignore"];
    if (!ig.is_array()) r.fail("collision_ignore", "expected an array of [link, link] pairs");
    for (size_t k = 0; k < ig.size(); ++k) {
      const std::string fld = "collision_ignore[" + std::to_string(k) + "]";
      if (!ig[k].is_array() || ig[k].size() != 2) r.fail(fld, "expected [link, link]");
      c.collision_ignore.emplace_back(r.str(ig[k][0], fld), r.str(ig[k][1], fld));
    }
  }
  if (root.contains("gains")) {
    const json& g = root["gains"];
    if (g.contains("torso")) {
      c.torso_kp = r.vec6(r.need(g["torso"], "kp", "gains.torso.kp"), "gains.torso.kp");
      c.torso_kv = r.vec6(r.need(g["torso"], "kv", "gains.torso.kv"), "gains.torso.kv");
    }
    if (g.contains("upper_body")) {
      const json& ub = g["upper_body"];
      if (ub.contains("kp")) c.upper_body_kp = r.num(ub["kp"], "gains.upper_body.kp");
      if (ub.contains("kv")) c.upper_body_kv = r.num(ub["kv"], "gains.upper_body.kv");
      if (ub.contains("joints")) {
        for (const auto& [jn, jg] : ub["joints"].items()) {
          const std::string fld = "gains.upper_body.joints." + jn;
          c.upper_body_joint_gains[jn] = {r.num(r.need(jg, "kp", fld + ".kp"), fld + ".kp"),
                                          r.num(r.need(jg, "kv", fld + ".kv"), fld + ".kv")};
        }
      }
    }
  }
  return c;
}

std::string robotConfigPath(const std::string& arg) {
  const fs::path p(arg);
  if (fs::is_directory(p)) {
    fs::path dir = p;
    if (dir.filename().empty()) dir = dir.parent_path();
    return (dir / (dir.filename().string() + ".json")).string();
  }
  return arg;
}

RobotFiles readRobotFiles(const std::string& arg, const std::string& urdf_override) {
  const std::string path = robotConfigPath(arg);
  constexpr size_t kMaxBytes = 16u << 20;  // a config is a few kB: a regular file, never more than this read
  std::string text, error;
  if (!readRegularFile(path, kMaxBytes, text, error))
    throw ConfigError(path + ": cannot read the robot config: " + error + " (a robot config is a regular file of at most 16 MiB)");
  RobotFiles files;
  files.config = parseRobotConfig(text, path);
  const std::string urdf = urdf_override.empty()
                               ? (fs::path(path).parent_path() / files.config.urdf).lexically_normal().string()
                               : urdf_override;
  files.urdf = readUrdf(urdf);
  return files;
}

Robot loadRobot(const std::string& arg, const std::string& urdf_override) {
  RobotFiles files = readRobotFiles(arg, urdf_override);
  return buildRobot(std::move(files.urdf), files.config);
}

}  // namespace mrac::formats
