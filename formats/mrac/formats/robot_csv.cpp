#include "mrac/formats/robot_csv.hpp"

#include <algorithm>
#include <charconv>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_reader.hpp"

namespace mrac::formats {

namespace {
// `x` as the stream writes it with precision 9 (printf's %.9g; std::to_chars gives the same
// characters, without the locale and the stream's state, about ten times faster).
char* put(char* p, char* end, double x) { return std::to_chars(p, end, x, std::chars_format::general, 9).ptr; }

// The header says what the rows are and whether they are safe to play to the end (docs/formats.md).
void header(std::ostream& o, const Model& m, double rate, const FeasibilityReport& rep, const RobotCsvOptions& s) {
  o.precision(9);
  o << "# mrac " << MRAC_VERSION << " robot trajectory, robot " << m.name << ", " << rate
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
}

// Rows of time, q, v (and tau with effort), all of the same length.
void rows(std::ostream& o, const Model& m, const Table& time, const Table& q, const Table& v, const Table& tau,
          const RobotCsvOptions& s) {
  // The rows, one at a time: at most 1 + 3 nj + 7 numbers of at most 16 characters and a comma each.
  const size_t nj = m.source_joint_order.size();
  std::string line(32 * (1 + 3 * nj + 7), '\0');
  char* const begin = line.data();
  char* const end = begin + line.size();
  for (int i = 0; i < time.rows() && o; ++i) {
    char* p = put(begin, end, time(i, 0));
    for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, q(i, m.jointQ(j)));
    for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, v(i, m.jointV(j)));
    if (s.effort)
      for (int j : m.source_joint_order) *p++ = ',', p = put(p, end, tau(i, m.jointV(j)));
    if (s.base)  // q = [p_WB (3), quaternion w x y z (4), joints] (docs/notation.md)
      for (int c = 0; c < 7; ++c) *p++ = ',', p = put(p, end, q(i, c));
    *p++ = '\n';
    o.write(begin, p - begin);
  }
}
}  // namespace

void writeRobotCsv(std::ostream& o, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                   const RobotCsvOptions& s) {
  header(o, m, r.rate, rep, s);
  rows(o, m, r.time, r.q, r.v, r.tau, s);
}

void writeRobotCsvFromOutput(std::ostream& o, const Model& m, const std::string& h5, double rate,
                             const FeasibilityReport& rep, const RobotCsvOptions& s) {
  const ClipOutputBlocks file(h5);
  header(o, m, rate, rep, s);
  constexpr int kBlock = 1024;
  Table time, q, v, tau;
  for (int first = 0; first < file.steps() && o; first += kBlock) {
    const int n = std::min(kBlock, file.steps() - first);
    file.read("time", 1, first, n, time);
    file.read("q", m.nq, first, n, q);
    file.read("v", m.nv, first, n, v);
    if (s.effort) file.read("tau", m.nv, first, n, tau);
    rows(o, m, time, q, v, tau, s);
  }
}

void writeRobotCsvFile(const std::string& path, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                       const RobotCsvOptions& opt) {
  AtomicTextFile f(path);
  writeRobotCsv(f.stream(), m, r, rep, opt);
  f.commit();
}

void writeRobotCsvFileFromOutput(const std::string& path, const Model& m, const std::string& h5, double rate,
                                 const FeasibilityReport& rep, const RobotCsvOptions& opt) {
  AtomicTextFile f(path);
  writeRobotCsvFromOutput(f.stream(), m, h5, rate, rep, opt);
  f.commit();
}

}  // namespace mrac::formats
