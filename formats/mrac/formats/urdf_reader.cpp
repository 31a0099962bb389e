#include "mrac/formats/urdf_reader.hpp"

#include "mrac/formats/regular_file.hpp"

#include <console_bridge/console.h>

#include <urdf_parser/urdf_parser.h>
#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

namespace mrac::formats {

namespace {

// urdfdom reports through console_bridge's global handler: capture it (serialised: the handler is global).
class Capture : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};
std::mutex g_console_mutex;

// Line of the first `<link name="...">` / `<joint name="...">` of every name, scanned once.
struct Lines {
  std::map<std::string, int> link, joint;
  explicit Lines(const std::string& xml) {
    int line = 1;
    for (size_t i = 0; i < xml.size(); ++i) {
      if (xml[i] == '\n') {
        ++line;
        continue;
      }
      if (xml[i] != '<') continue;
      const bool is_link = xml.compare(i, 6, "<link ") == 0, is_joint = xml.compare(i, 7, "<joint ") == 0;
      if (!is_link && !is_joint) continue;
      const size_t end = xml.find('>', i);
      const size_t n = xml.find("name=\"", i);
      if (end == std::string::npos || n == std::string::npos || n > end) continue;
      const size_t q = xml.find('"', n + 6);
      if (q == std::string::npos || q > end) continue;
      (is_link ? link : joint).emplace(xml.substr(n + 6, q - n - 6), line);
    }
  }
  static int of(const std::map<std::string, int>& m, const std::string& name) {
    auto it = m.find(name);
    return it == m.end() ? 0 : it->second;
  }
};

Pose toPose(const urdf::Pose& p) {
  double w, x, y, z;
  p.rotation.getQuaternion(x, y, z, w);
  return Pose(quatToRot(w, x, y, z), Vec3(p.position.x, p.position.y, p.position.z));
}

}  // namespace

ModelDescription parseUrdf(const std::string& xml, const std::string& source) {
  urdf::ModelInterfaceSharedPtr urdf;
  std::string messages;
  {
    std::lock_guard<std::mutex> lock(g_console_mutex);
    Capture cap;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&cap);
    try {
      urdf = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      cap.messages += e.what();
      urdf.reset();
    }
    console_bridge::useOutputHandler(previous);
    messages = cap.messages;
  }
  if (!urdf)
    throw ModelError(source + ": malformed URDF: " + (messages.empty() ? "urdfdom could not parse it" : messages));

  ModelDescription d;
  d.name = urdf->getName();
  d.source = source;
  std::vector<urdf::LinkSharedPtr> links;
  urdf->getLinks(links);
  // urdfdom keeps links in a map: restore the file order so the compiled body order follows the file.
  const Lines lines(xml);
  std::sort(links.begin(), links.end(), [&](const urdf::LinkSharedPtr& a, const urdf::LinkSharedPtr& b) {
    return Lines::of(lines.link, a->name) < Lines::of(lines.link, b->name);
  });
  auto where = [&](const std::string& tag, const std::string& name) {
    const int line = Lines::of(tag == "link" ? lines.link : lines.joint, name);
    return line > 0 ? " (line " + std::to_string(line) + ")" : std::string();
  };
  for (const auto& l : links) {
    LinkDescription ld;
    ld.name = l->name;
    if (l->inertial) {
      ld.has_inertial = true;
      ld.mass = l->inertial->mass;
      ld.inertial_origin = toPose(l->inertial->origin);
      const auto& in = *l->inertial;
      ld.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const std::string bad = checkInertial(ld);
      if (!bad.empty()) throw ModelError(source + ": link '" + ld.name + "'" + where("link", ld.name) + ": " + bad);
    }
    d.links.push_back(ld);
  }
  // Joints in file order too.
  std::vector<urdf::JointSharedPtr> joints;
  for (const auto& [name, j] : urdf->joints_) joints.push_back(j);
  std::sort(joints.begin(), joints.end(), [&](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
    return Lines::of(lines.joint, a->name) < Lines::of(lines.joint, b->name);
  });
  for (const auto& j : joints) {
    JointDescription jd;
    jd.name = j->name;
    jd.parent = j->parent_link_name;
    jd.child = j->child_link_name;
    jd.origin = toPose(j->parent_to_joint_origin_transform);
    jd.axis = Vec3(j->axis.x, j->axis.y, j->axis.z);
    switch (j->type) {
      case urdf::Joint::REVOLUTE: jd.type = JointType::Revolute; break;
      case urdf::Joint::CONTINUOUS: jd.type = JointType::Continuous; break;
      case urdf::Joint::PRISMATIC: jd.type = JointType::Prismatic; break;
      case urdf::Joint::FIXED: jd.type = JointType::Fixed; break;
      case urdf::Joint::FLOATING: jd.type = JointType::Floating; break;
      default:
        throw ModelError(source + ": joint '" + jd.name + "'" + where("joint", jd.name) +
                         ": joint type is not supported (mrac takes revolute, continuous, prismatic, fixed, floating)");
    }
    if (j->limits) {
      jd.has_limits = true;
      jd.lower = j->limits->lower;
      jd.upper = j->limits->upper;
      jd.velocity = j->limits->velocity;
      jd.effort = j->limits->effort;
    }
    if ((jd.type == JointType::Revolute || jd.type == JointType::Prismatic) && !j->limits)
      throw ModelError(source + ": joint '" + jd.name + "'" + where("joint", jd.name) + ": <limit> is required for a " +
                       (jd.type == JointType::Revolute ? "revolute" : "prismatic") + " joint");
    d.joints.push_back(jd);
  }
  return d;
}

ModelDescription readUrdf(const std::string& path) {
  // The largest humanoid URDFs are a few hundred kB: a regular file of at most 64 MiB, never more read.
  constexpr size_t kMaxBytes = 64u << 20;
  std::string text, error;
  if (!readRegularFile(path, kMaxBytes, text, error))
    throw ModelError(path + ": cannot read the URDF file: " + error + " (a URDF is a regular file of at most 64 MiB)");
  return parseUrdf(text, path);
}

}  // namespace mrac::formats
