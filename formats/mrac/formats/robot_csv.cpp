#include "mrac/formats/robot_csv.hpp"

#include <sstream>

#include "mrac/formats/hdf5_writer.hpp"

namespace mrac::formats {


// The header says what the rows are and whether they are safe to play to the end (docs/formats.md).
void writeRobotCsv(std::ostream& o, const Model& m, const ClipResult& r, const FeasibilityReport& rep, const RobotCsvOptions& s) {
  o.precision(9);
  o << "# mrac " << MRAC_VERSION << " robot trajectory, robot " << m.name << ", " << r.rate
    << " Hz, joints in URDF order (docs/formats.md)\n";
  o << "# units: time s; joint positions rad (m for prismatic joints); velocities rad/s (m/s)";
  if (s.effort) o << "; efforts N m (N)";
  if (s.base) o << "; base position m and orientation quaternion w x y z, in the world frame (z up, soles on the floor)";
  o << "\n";
  const bool moving = rep.end_speed >= 1e-3;
  o << "# status: "
    << (moving ? "ends moving (balance was lost and no stop kept it): do not play past usable_until_s"
               : rep.stopped ? "stopped (balance is lost later in the clip: the rows follow the clip until usable_until_s, then come "
                               "to rest and return to standing)"
                             : "complete (the whole clip, from and back to the standing posture at rest)")
    << "\n";
  o << "# usable_until_s: " << rep.usable_until << "\n";
  // The verdict too: a balanced trajectory may still ask a joint for more than its torque limit.
  std::string why = rep.reasons.empty() ? std::string() : rep.reasons.front();
  for (char& ch : why)
    if (ch == '\n' || ch == '\r') ch = ' ';
  o << "# verdict: " << verdictName(rep.verdict) << (why.empty() ? "" : " (" + why + ")") << "\n";
  o << "time";
  for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)];
  for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)] << "_vel";
  if (s.effort)
    for (int j : m.source_joint_order) o << "," << m.joint_name[m.bodyOfJoint(j)] << "_effort";
  if (s.base) o << ",base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz";
  o << "\n";
  for (int i = 0; i < r.steps(); ++i) {
    o << r.time(i, 0);
    for (int j : m.source_joint_order) o << "," << r.q(i, 7 + j);
    for (int j : m.source_joint_order) o << "," << r.v(i, 6 + j);
    if (s.effort)
      for (int j : m.source_joint_order) o << "," << r.tau(i, 6 + j);
    if (s.base)  // q = [p_WB (3), quaternion w x y z (4), joints] (docs/notation.md)
      for (int c = 0; c < 7; ++c) o << "," << r.q(i, c);
    o << "\n";
  }
}

void writeRobotCsvFile(const std::string& path, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                       const RobotCsvOptions& opt) {
  std::ostringstream o;
  writeRobotCsv(o, m, r, rep, opt);
  writeFileAtomic(path, o.str());
}

}  // namespace mrac::formats
