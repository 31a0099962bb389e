#include "mrac/formats/robot_csv.hpp"

#include <charconv>

#include "mrac/formats/atomic_file.hpp"

namespace mrac::formats {

namespace {
// `x` as the stream writes it with precision 9 (printf's %.9g; std::to_chars gives the same
// characters, without the locale and the stream's state, about ten times faster).
char* put(char* p, char* end, double x) { return std::to_chars(p, end, x, std::chars_format::general, 9).ptr; }
}  // namespace

// The header says what the rows are and whether they are safe to play to the end (docs/formats.md).
void writeRobotCsv(std::ostream& o, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                   const RobotCsvOptions& s) {
  o.precision(9);
  o << "# mrac " << MRAC_VERSION << " robot trajectory, robot " << m.name << ", " << r.rate
    << " Hz, joints in URDF order (docs/formats.md)\n";
  o << "# units: time s; joint positions rad (m for prismatic joints); velocities rad/s (m/s)";
  if (s.effort) o << "; efforts N m (N)";
  if (s.base)
    o << "; base position m and orientation quaternion w x y z, in the world frame (z up, soles on the floor)";
  o << "\n";
  const bool moving = rep.end_speed >= 1e-3;
  o << "# status: "
    << (moving ? "ends moving (balance was lost and no stop kept it): do not play past usable_until_s"
        : rep.stopped
            ? "stopped (balance is lost later in the clip: the rows follow the clip until usable_until_s, then come "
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
  // The rows, one at a time: at most 1 + 3 nj + 7 numbers of at most 16 characters and a comma each.
  const size_t nj = m.source_joint_order.size();
  std::string line(32 * (1 + 3 * nj + 7), '\0');
  char* const begin = line.data();
  char* const end = begin + line.size();
  for (int i = 0; i < r.steps() && o; ++i) {
    char* p = put(begin, end, r.time(i, 0));
    for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, r.q(i, m.jointQ(j)));
    for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, r.v(i, m.jointV(j)));
    if (s.effort)
      for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, r.tau(i, m.jointV(j)));
    if (s.base)  // q = [p_WB (3), quaternion w x y z (4), joints] (docs/notation.md)
      for (int c = 0; c < 7; ++c) *p++ = ',', p = put(p, end, r.q(i, c));
    *p++ = '\n';
    o.write(begin, p - begin);
  }
}

void writeRobotCsvFile(const std::string& path, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                       const RobotCsvOptions& opt) {
  AtomicTextFile f(path);
  writeRobotCsv(f.stream(), m, r, rep, opt);
  f.commit();
}

}  // namespace mrac::formats
