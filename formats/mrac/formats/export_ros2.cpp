// The ROS 2 export (export.hpp writeRos2Trajectory, docs/formats.md "ros2"): a
// trajectory_msgs/msg/JointTrajectory as YAML (what `ros2 topic pub TOPIC trajectory_msgs/msg/JointTrajectory
// "$(cat FILE)"` and a rosbag-less loader read: yaml.safe_load, then the message's fields), and the
// floating base, which a JointTrajectory cannot carry, as a nav_msgs/msg/Path YAML beside it.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/export.hpp"

namespace mrac::formats {

std::string yamlNumber(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);  // shortest round trip
  std::string s(buf, res.ptr);
  const size_t e = s.find('e');
  std::string mant = s.substr(0, e), expo = e == std::string::npos ? "" : s.substr(e + 1);
  if (mant.find('.') == std::string::npos) mant += ".0";
  if (!expo.empty() && expo[0] != '-' && expo[0] != '+') expo = "+" + expo;
  return expo.empty() ? mant : mant + "e" + expo;
}

namespace {

// A YAML double-quoted scalar (joint names come from URDFs).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", static_cast<unsigned char>(c));
      out += b;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// builtin_interfaces/Duration of t >= 0 s: {sec, nanosec}, rounded to the nanosecond.
std::string duration(double t) {
  long long ns = std::llround(t * 1e9);
  if (ns < 0) ns = 0;
  return "{sec: " + std::to_string(ns / 1000000000) + ", nanosec: " + std::to_string(ns % 1000000000) + "}";
}

void list(std::ostream& o, const Eigen::Ref<const VecX>& x, int from) {
  o << '[';
  for (int i = from; i < x.size(); ++i) o << (i > from ? ", " : "") << yamlNumber(x(i));
  o << ']';
}

void comments(std::ostream& o, const std::string& what, const std::string& robot, const ExportMotion& m) {
  o << "# mrac " << MRAC_VERSION << ": " << what << ", robot " << robot << ", " << m.frames() << " points at "
    << yamlNumber(m.fps) << " Hz (recorded at " << yamlNumber(m.source_rate) << " Hz; docs/formats.md \"ros2\")\n";
  o << (m.clip_only ? "# --clip-only: the rows from clip_start_s to usable_until_s; time_from_start 0 is the first, "
                      "at output time "
                    : "# time_from_start 0 is the output's first row, standing: the clip's first frame is at ")
    << (m.clip_only ? yamlNumber(m.time(0, 0)) + "; clip_start_s " : std::string("clip_start_s "))
    << yamlNumber(m.clip_start) << ", the clip's last frame followed at clip_end_s " << yamlNumber(m.clip_end)
    << "; usable_until_s " << yamlNumber(m.usable_until) << (m.stopped ? " (stopped: brought to rest there)" : "")
    << "\n";
}

}  // namespace

void writeRos2Trajectory(const std::string& path, const std::string& base_path, const std::string& robot_name,
                         const ExportMotion& m) {
  const double t0 = m.time(0, 0);
  {
    AtomicTextFile f(path);
    std::ostream& o = f.stream();
    comments(o, "trajectory_msgs/msg/JointTrajectory", robot_name, m);
    o << "# units: positions rad (m for prismatic joints), velocities rad/s, accelerations rad/s^2, effort N m "
         "(inverse dynamics of the balanced motion); the floating base is in "
      << quoted(std::filesystem::path(base_path).filename().string()) << "\n";
    o << "header:\n  stamp: {sec: 0, nanosec: 0}\n  frame_id: \"\"\n";
    o << "joint_names: [";
    for (size_t j = 0; j < m.joint_names.size(); ++j) o << (j ? ", " : "") << quoted(m.joint_names[j]);
    o << "]\npoints:\n";
    for (int k = 0; k < m.frames(); ++k) {
      o << "- positions: ";
      list(o, m.q[k], 7);
      o << "\n  velocities: ";
      list(o, m.v[k], 6);
      o << "\n  accelerations: ";
      list(o, m.a[k], 6);
      o << "\n  effort: ";
      list(o, m.tau[k], 6);
      o << "\n  time_from_start: " << duration(m.time(k, 0) - t0) << "\n";
    }
    f.commit();
  }
  AtomicTextFile f(base_path);
  std::ostream& o = f.stream();
  comments(o, "nav_msgs/msg/Path of the floating base (the base link's origin and orientation)", robot_name, m);
  o << "# frame world: z up, the floor at z = 0; each pose's stamp is its time from the start (as time_from_start)\n";
  o << "header:\n  stamp: {sec: 0, nanosec: 0}\n  frame_id: world\nposes:\n";
  for (int k = 0; k < m.frames(); ++k) {
    const auto q = m.q[k];
    o << "- header: {stamp: " << duration(m.time(k, 0) - t0) << ", frame_id: world}\n";
    o << "  pose:\n    position: {x: " << yamlNumber(q(0)) << ", y: " << yamlNumber(q(1)) << ", z: " << yamlNumber(q(2))
      << "}\n    orientation: {x: " << yamlNumber(q(4)) << ", y: " << yamlNumber(q(5)) << ", z: " << yamlNumber(q(6))
      << ", w: " << yamlNumber(q(3)) << "}\n";
  }
  f.commit();
}

}  // namespace mrac::formats
