#include "mrac/formats/robot_loader.hpp"

#include "mrac/ik/ik_settings.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrac/data.hpp"
#include "mrac/formats/json_error_line.hpp"
#include "mrac/formats/nearest_name.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "mrac/kinematics.hpp"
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

// The line of an object key of a JSON text (already parsed: well formed) by its path, the keys and array
// indices from the root each after a '/' ("/feet/right/link", "/collision_capsules/0/radius"); 0 when
// absent. Only keys at the path's depth are compared (a message's cost, not the normal path's).
long keyLine(const std::string& text, const std::string& path) {
  const size_t depth = static_cast<size_t>(std::count(path.begin(), path.end(), '/'));
  struct Level {
    bool object;
    std::string key;
    long index = 0;
    bool expect_key = true;
  };
  std::vector<Level> stack;
  long line = 1;
  auto prefix = [&](size_t levels) {
    std::string p;
    for (size_t i = 0; i < levels; ++i) p += "/" + (stack[i].object ? stack[i].key : std::to_string(stack[i].index));
    return p;
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
    } else if (c == '"') {
      std::string str;
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\' && i + 1 < text.size()) {
          const char e = text[++i];
          str += e == 'n' ? '\n' : e == 't' ? '\t' : e;  // \" \\ \/ (a \u escape stays as its letters)
        } else {
          str += text[i];
        }
      }
      if (!stack.empty() && stack.back().object && stack.back().expect_key) {
        stack.back().key = str;
        stack.back().expect_key = false;
        if (stack.size() == depth && prefix(depth) == path) return line;
      }
    } else if (c == '{' || c == '[') {
      stack.push_back({c == '{', "", 0, true});
    } else if ((c == '}' || c == ']') && !stack.empty()) {
      stack.pop_back();
    } else if (c == ',' && !stack.empty()) {
      if (stack.back().object)
        stack.back().expect_key = true;
      else
        ++stack.back().index;
    }
  }
  return 0;
}

// Refuses keys a config does not define (a misspelt "colision_capsules" would silently turn self-
// collision off), naming the file, the line and the nearest known key.
struct KeyCheck {
  const std::string& source;
  const std::string& text;
  void object(const json& obj, const std::string& path, const std::string& field,
              const std::vector<std::string>& known) const {
    if (!obj.is_object()) return;  // a wrong type is the field reader's to report
    for (const auto& [key, value] : obj.items()) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const long at = keyLine(text, path + "/" + key);
      const std::string near = nearestName(key, known);
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw ConfigError(source + ": " + (at > 0 ? "line " + std::to_string(at) + ": " : std::string()) +
                        (field.empty() ? "" : field + ".") + key + ": unknown key" +
                        (near.empty() ? "" : " (did you mean '" + near + "'?)") + "; the keys " +
                        (field.empty() ? "of a robot config" : "of " + field) + " are " + list);
    }
  }
  void config(const json& root) const {
    object(root, "", "",
           {"name", "urdf", "urdf_source", "base_link", "extra_frames", "feet", "task_frames", "landmark_map",
            "standing_posture", "collision_capsules", "collision_ignore", "ik_locked_joints", "gains", "ik",
            "support_margin_fraction"});
    if (root.contains("ik")) {
      std::vector<std::string> keys;
      for (const ik::IkSetting& s : ik::ikSettings()) keys.push_back(s.key);
      object(root["ik"], "/ik", "ik", keys);
    }
    if (root.contains("extra_frames") && root["extra_frames"].is_object())
      for (const auto& [name, f] : root["extra_frames"].items())
        object(f, "/extra_frames/" + name, "extra_frames." + name, {"parent", "xyz", "rpy"});
    if (root.contains("feet")) {
      const json& feet = root["feet"];
      object(feet, "/feet", "feet", {"right", "left"});
      for (const char* side : {"right", "left"})
        if (feet.is_object() && feet.contains(side))
          object(feet[side], std::string("/feet/") + side, std::string("feet.") + side,
                 {"link", "ankle_frame", "sole_frame", "sole_polygon", "leg_joints"});
    }
    if (root.contains("collision_capsules") && root["collision_capsules"].is_array())
      for (size_t k = 0; k < root["collision_capsules"].size(); ++k)
        object(root["collision_capsules"][k], "/collision_capsules/" + std::to_string(k),
               "collision_capsules[" + std::to_string(k) + "]", {"link", "p0", "p1", "radius"});
    if (root.contains("gains")) {
      const json& g = root["gains"];
      object(g, "/gains", "gains", {"torso", "upper_body"});
      if (g.is_object() && g.contains("torso")) object(g["torso"], "/gains/torso", "gains.torso", {"kp", "kv"});
      if (g.is_object() && g.contains("upper_body")) {
        const json& ub = g["upper_body"];
        object(ub, "/gains/upper_body", "gains.upper_body", {"kp", "kv", "joints"});
        if (ub.is_object() && ub.contains("joints") && ub["joints"].is_object())
          for (const auto& [jn, jg] : ub["joints"].items())
            object(jg, "/gains/upper_body/joints/" + jn, "gains.upper_body.joints." + jn, {"kp", "kv"});
      }
    }
  }
};

}  // namespace

RobotConfig parseRobotConfig(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(source + ": line " + std::to_string(jsonErrorLine(text, e.byte, e.what())) +
                      ": malformed JSON: " + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number beyond double (1e999)
    throw ConfigError(source + ": line " + std::to_string(jsonErrorLine(text, 0, e.what())) +
                      ": malformed JSON: " + e.what());
  }
  const Reader r{source};
  if (!root.is_object()) r.fail("(top level)", "expected a JSON object");
  KeyCheck{source, text}.config(root);
  RobotConfig c;
  c.source = source;
  c.name = root.contains("name") ? r.str(root["name"], "name") : std::string();
  c.urdf = r.str(r.need(root, "urdf", "urdf"), "urdf");
  if (root.contains("urdf_source")) c.urdf_source = r.str(root["urdf_source"], "urdf_source");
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
      if (!known)
        r.fail(
            "landmark_map." + k,
            "not a landmark (pelvis, chest, head, r_shoulder, r_elbow, r_hand, l_..., r_hip, r_knee, r_ankle, l_...)");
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
  if (root.contains("ik_locked_joints")) {
    const json& lj = root["ik_locked_joints"];
    if (!lj.is_array()) r.fail("ik_locked_joints", "expected an array of joint names");
    for (size_t k = 0; k < lj.size(); ++k)
      c.ik_locked_joints.push_back(r.str(lj[k], "ik_locked_joints[" + std::to_string(k) + "]"));
  }
  if (root.contains("support_margin_fraction")) {
    c.support_margin_fraction = r.num(root["support_margin_fraction"], "support_margin_fraction");
    if (!(c.support_margin_fraction > 0 && c.support_margin_fraction < 0.5))
      r.fail(
          "support_margin_fraction",
          "expected a fraction of the sole's length above 0 and below 0.5 (half the sole or more leaves no support)");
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
  if (root.contains("ik")) {  // IK bounds and task weights (mrac/ik/ik_settings.hpp): keys checked above
    const json& ikj = root["ik"];
    if (!ikj.is_object()) r.fail("ik", "expected an object of IK settings (docs/robot-config.md \"ik\")");
    for (const auto& [key, value] : ikj.items()) {
      const ik::IkSetting& setting = *ik::findIkSetting(key);
      const long at = keyLine(text, "/ik/" + key);
      const std::string field = (at > 0 ? "line " + std::to_string(at) + ": " : std::string()) + "ik." + key;
      if (!value.is_number()) r.fail(field, ik::ikSettingExpected(setting) + ", got " + value.type_name());
      const double x = value.get<double>();
      if (!(std::isfinite(x) && (setting.lo_open ? x > setting.lo : x >= setting.lo) && x <= setting.hi))
        r.fail(field, value.dump() + ": " + ik::ikSettingExpected(setting));
      c.ik_settings.emplace_back(key, x);
    }
  }
  return c;
}

namespace {
// The colon-separated folders of the environment variable `var`, then those of `fallback` (compiled in).
std::vector<std::string> searchPath(const char* var, const char* fallback) {
  std::vector<std::string> dirs;
  for (const char* list : {static_cast<const char*>(std::getenv(var)), fallback}) {
    if (!list) continue;
    const std::string s = list;
    for (size_t start = 0; start <= s.size();) {
      const size_t end = std::min(s.find(':', start), s.size());
      if (end > start) dirs.push_back(fs::path(s.substr(start, end - start)).lexically_normal().string());
      start = end + 1;
    }
  }
  return dirs;
}
std::string joined(const std::vector<std::string>& dirs) {
  std::string s;
  for (const std::string& d : dirs) s += (s.empty() ? "" : ":") + d;
  return s.empty() ? std::string("(empty)") : s;
}
// A robot name as `--robot` takes it: letters, digits, '_', '-', '.' (no path separator).
bool isRobotName(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}
}  // namespace

std::vector<std::string> robotModelDirs() { return searchPath("MRAC_MODELS_PATH", bundledModelsDir().c_str()); }

std::vector<std::string> robotDescriptionPath() { return searchPath("MRAC_ROBOT_PATH", MRAC_ROBOT_PATH_DEFAULT); }

std::vector<NamedRobot> namedRobots() {
  std::vector<NamedRobot> out;
  for (const std::string& d : robotModelDirs()) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    std::vector<NamedRobot> here;
    for (const fs::directory_entry& e : fs::directory_iterator(d, ec)) {
      const std::string name = e.path().filename().string();
      const fs::path config = e.path() / (name + ".json");
      if (!isRobotName(name) || !fs::is_regular_file(config, ec)) continue;
      const bool shadowed = std::any_of(out.begin(), out.end(), [&](const NamedRobot& r) { return r.name == name; });
      if (!shadowed) here.push_back({name, config.string()});
    }
    std::sort(here.begin(), here.end(), [](const NamedRobot& a, const NamedRobot& b) { return a.name < b.name; });
    out.insert(out.end(), here.begin(), here.end());
  }
  return out;
}

std::string robotConfigPath(const std::string& arg) {
  const fs::path p(arg);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    fs::path dir = p;
    if (dir.filename().empty()) dir = dir.parent_path();
    return (dir / (dir.filename().string() + ".json")).string();
  }
  if (fs::exists(p, ec) || !isRobotName(arg) || p.extension() == ".json") return arg;
  // A robot by name: the first models folder that has it.
  std::string names;
  for (const NamedRobot& r : namedRobots()) {
    if (r.name == arg) return r.config;
    names += (names.empty() ? "" : ", ") + r.name;
  }
  throw ConfigError("no robot named '" + arg + "' (and no file or folder of that name here): the robots by name are " +
                    (names.empty() ? std::string("none") : names) + " (models folders " + joined(robotModelDirs()) +
                    ", MRAC_MODELS_PATH adds folders); or pass a robot folder or config file");
}

std::string resolveUrdf(const RobotConfig& config) {
  const std::string& u = config.urdf;
  const std::string scheme = "package://";
  if (u.compare(0, scheme.size(), scheme) != 0)
    return (fs::path(config.source).parent_path() / u).lexically_normal().string();
  const std::string rest = u.substr(scheme.size());
  const size_t slash = rest.find('/');
  if (slash == 0 || slash == std::string::npos || slash + 1 == rest.size())
    throw ConfigError(config.source + ": urdf: '" + u + "' is not package://PACKAGE/PATH");
  const std::vector<std::string> dirs = robotDescriptionPath();
  std::error_code ec;
  for (const std::string& d : dirs) {
    const fs::path f = fs::path(d) / rest;
    if (fs::is_regular_file(f, ec)) return f.lexically_normal().string();
  }
  throw ConfigError(config.source + ": urdf: " + u + " is not in the robot description path (" + joined(dirs) +
                    "): the folder " + rest.substr(0, slash) + "/ holding " + rest.substr(slash + 1) +
                    " is in none of them" +
                    (config.urdf_source.empty() ? std::string() : "; get it from " + config.urdf_source) +
                    ", then set MRAC_ROBOT_PATH to the folder that holds " + rest.substr(0, slash) +
                    "/ (colon-separated, like ROS_PACKAGE_PATH), or pass --urdf FILE");
}

RobotFiles readRobotFiles(const std::string& arg, const std::string& urdf_override) {
  const std::string path = robotConfigPath(arg);
  constexpr size_t kMaxBytes = 16u << 20;  // a config is a few kB: a regular file, never more than this read
  std::string text, error;
  if (!readRegularFile(path, kMaxBytes, text, error))
    throw ConfigError(path + ": cannot read the robot config: " + error +
                      " (a robot config is a regular file of at most 16 MiB)");
  RobotFiles files;
  files.config = parseRobotConfig(text, path);
  const std::string urdf = urdf_override.empty() ? resolveUrdf(files.config) : urdf_override;
  files.urdf = readUrdf(urdf);
  return files;
}

void checkSoles(const Robot& robot) {
  const RobotConfig& cfg = robot.config;
  const char* side_name[2] = {"right", "left"};
  auto fail = [&](const std::string& field, const std::string& what) {
    throw ConfigError(cfg.source + ": " + field + ": " + what);
  };
  // Convex: every turn to the left (counter-clockwise, collinear vertices allowed), turning once around.
  for (int s = 0; s < 2; ++s) {
    const auto& poly = cfg.feet[s].sole_polygon;
    const size_t n = poly.size();
    double turning = 0;
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d a = poly[k], b = poly[(k + 1) % n], c = poly[(k + 2) % n];
      const Eigen::Vector2d u = b - a, w = c - b;
      const double cross = u.x() * w.y() - u.y() * w.x();
      const double scale = u.norm() * w.norm();
      if (cross < -1e-9 * scale)
        fail(std::string("feet.") + side_name[s] + ".sole_polygon[" + std::to_string((k + 1) % n) + "]",
             "the sole polygon is not convex: it turns clockwise at this vertex (the support polygon must be convex, "
             "vertices counter-clockwise)");
      if (scale > 0) turning += std::atan2(cross, u.dot(w));
    }
    if (n >= 3 && std::abs(turning - 2 * M_PI) > 1e-6)
      fail(std::string("feet.") + side_name[s] + ".sole_polygon",
           "the sole polygon is not convex: its edges wind " +
               std::to_string(static_cast<int>(std::lround(turning / (2 * M_PI)))) +
               " times around (a self-intersecting polygon)");
  }
  // In the standing posture: both sole frames upright and at one height (each on its sole's surface).
  const Model& m = robot.model;
  Data d(m);
  forwardKinematics(m, d, robot.standing_q);
  Pose sole[2];
  for (int s = 0; s < 2; ++s) {
    sole[s] = framePlacement(m, d, robot.feet[s].sole_frame);
    const double up = sole[s].R(2, 2);
    const std::string field = std::string("feet.") + side_name[s] + ".sole_frame";
    if (up < 0)
      fail(field, "the sole frame '" + cfg.feet[s].sole_frame +
                      "' is upside down in the standing posture: its z axis points down (z must be the outward sole "
                      "normal, up when standing)");
    const double tilt = std::acos(std::min(1.0, up));
    if (tilt > 0.2)
      fail(field, "the sole frame '" + cfg.feet[s].sole_frame + "' is tilted by " +
                      std::to_string(tilt * 180 / M_PI).substr(0, 5) +
                      " degrees from the floor in the standing posture (at most 11: its z axis is the sole normal)");
  }
  const double dz = sole[1].p.z() - sole[0].p.z();
  if (std::abs(dz) > 0.005)
    fail("feet.left.sole_frame", "the soles are at different heights in the standing posture: the left sole frame '" +
                                     cfg.feet[1].sole_frame + "' is " + std::to_string(dz * 100).substr(0, 6) +
                                     " cm above the right one '" + cfg.feet[0].sole_frame +
                                     "' (each sole frame must lie on its sole's surface; at most 0.5 cm apart)");
}

Robot loadRobot(const std::string& arg, const std::string& urdf_override) {
  RobotFiles files = readRobotFiles(arg, urdf_override);
  Robot robot = buildRobot(std::move(files.urdf), files.config);
  checkSoles(robot);
  return robot;
}

}  // namespace mrac::formats
