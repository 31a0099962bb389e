#include "mrac/ik/ik_settings.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace mrac::ik {

namespace {
std::string number(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}
}  // namespace

const std::vector<IkSetting>& ikSettings() {
  // clang-format off
  static const std::vector<IkSetting> s = {
    {"max_acceleration", "rad/s^2", 0, 1e4, true, "joint acceleration bound of the upper body's raw steps (and of the legs through the torso follower)", [](IkOptions& o) -> double& { return o.max_acceleration; }},
    {"velocity_scale", "", 0, 1, true, "fraction of the URDF velocity limits the IK uses", [](IkOptions& o) -> double& { return o.velocity_scale; }},
    {"limit_gain", "1/s", 0, 1e3, true, "joints approach their position limits no faster than this times the distance", [](IkOptions& o) -> double& { return o.limit_gain; }},
    {"limit_security", "rad", 0, 0.5, false, "joints stop this far from their position limits", [](IkOptions& o) -> double& { return o.limit_security; }},
    {"hand_position_weight", "1/m^2", 0, 1e3, false, "weight of the hands' position task", [](IkOptions& o) -> double& { return o.hand.position; }},
    {"hand_orientation_weight", "1/rad^2", 0, 1e3, false, "weight of the hands' orientation task", [](IkOptions& o) -> double& { return o.hand.orientation; }},
    {"elbow_weight", "1/m^2", 0, 1e3, false, "weight of the elbows' position task", [](IkOptions& o) -> double& { return o.elbow.position; }},
    {"shoulder_weight", "1/m^2", 0, 1e3, false, "weight of the shoulders' position task", [](IkOptions& o) -> double& { return o.shoulder.position; }},
    {"head_position_weight", "1/m^2", 0, 1e3, false, "weight of the head's position task", [](IkOptions& o) -> double& { return o.head.position; }},
    {"head_orientation_weight", "1/rad^2", 0, 1e3, false, "weight of the head's orientation task", [](IkOptions& o) -> double& { return o.head.orientation; }},
    {"chest_position_weight", "1/m^2", 0, 1e3, false, "weight of the chest's position task", [](IkOptions& o) -> double& { return o.chest.position; }},
    {"chest_orientation_weight", "1/rad^2", 0, 1e3, false, "weight of the chest's orientation task", [](IkOptions& o) -> double& { return o.chest.orientation; }},
    {"posture_weight", "1/rad^2", 0, 1, false, "pull towards the standing posture", [](IkOptions& o) -> double& { return o.posture_weight; }},
    {"damping", "", 0, 1, false, "damping of the least squares", [](IkOptions& o) -> double& { return o.damping; }},
    {"gain", "1/s", 0, 1e3, false, "feedback gain of the tasks' tracking error", [](IkOptions& o) -> double& { return o.gain; }},
    {"max_feedback_speed", "m/s", 0, 100, true, "the feedback's task speed is saturated here", [](IkOptions& o) -> double& { return o.max_feedback_speed; }},
    {"max_feedback_rate", "rad/s", 0, 100, true, "the feedback's task angular speed is saturated here", [](IkOptions& o) -> double& { return o.max_feedback_rate; }},
    {"collision_influence", "m", 0.09, 1, true, "capsule pairs closer than this are constrained (above the largest --collision-margin, 0.09 m)", [](IkOptions& o) -> double& { return o.collision_influence; }},
    {"collision_deceleration", "m/s^2", 0, 1e3, true, "capsules approaching each other brake at most this hard", [](IkOptions& o) -> double& { return o.collision_deceleration; }},
    {"torso_gain", "1/s", 0, 1e3, true, "the base's pursuit of its clamped target", [](IkOptions& o) -> double& { return o.torso_gain; }},
    {"torso_max_tilt", "rad", 0, 1.4, true, "roll and pitch of the base relative to the feet frame", [](IkOptions& o) -> double& { return o.torso.max_tilt; }},
    {"torso_max_yaw", "rad", 0, 2.9, true, "yaw of the base relative to the feet frame", [](IkOptions& o) -> double& { return o.torso.max_yaw; }},
    {"torso_max_forward", "m", 0, 1, false, "base origin ahead of or behind the feet centre", [](IkOptions& o) -> double& { return o.torso.max_forward; }},
    {"torso_max_lateral", "m", 0, 1, false, "base origin to either side of the feet centre", [](IkOptions& o) -> double& { return o.torso.max_lateral; }},
    {"knee_margin", "rad", 0, 1.5, false, "knees never straighter than this", [](IkOptions& o) -> double& { return o.torso.knee_margin; }},
    {"leg_limit_margin", "rad", 0, 0.5, false, "leg joints kept this far inside their URDF limits", [](IkOptions& o) -> double& { return o.torso.leg_limit_margin; }},
  };
  // clang-format on
  return s;
}

const IkSetting* findIkSetting(const std::string& key) {
  for (const IkSetting& s : ikSettings())
    if (key == s.key) return &s;
  return nullptr;
}

std::string ikSettingExpected(const IkSetting& s) {
  return std::string("expected a number in ") + (s.lo_open ? "(" : "[") + number(s.lo) + ", " + number(s.hi) + "]" +
         (*s.unit ? std::string(" ") + s.unit : std::string()) + " (" + s.meaning + ")";
}

void applyIkSettings(const std::vector<std::pair<std::string, double>>& settings, IkOptions& o) {
  for (const auto& [key, value] : settings) {
    const IkSetting* s = findIkSetting(key);
    if (!s) throw std::invalid_argument("ik." + key + ": unknown IK setting");
    if (!(std::isfinite(value) && (s->lo_open ? value > s->lo : value >= s->lo) && value <= s->hi))
      throw std::invalid_argument("ik." + key + ": " + number(value) + ": " + ikSettingExpected(*s));
    s->field(o) = value;
  }
}

}  // namespace mrac::ik
