#include "verify_clip.hpp"

#include <stdexcept>

#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"

namespace mrac::tool {

void addVerifyFlags(CLI::App* sub, VerifySettings& s) {
  sub->add_option("--pd-bandwidth", s.pd_bandwidth, "Simulation: joint PD bandwidth of the upper body [Hz]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--pd-leg-bandwidth", s.pd_leg_bandwidth, "Simulation: joint PD bandwidth of the legs, on the inertia they carry [Hz]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--sim-timestep", s.sim_timestep, "Simulation time step [s]")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--sim-contact-timeconst", s.contact_timeconst, "Simulation: time constant of the sole contacts (MuJoCo solref) [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--slip-limit", s.slip_limit, "Simulation: foot slip beyond this is sliding [m]")->capture_default_str()->check(CLI::PositiveNumber);
}

#ifdef MRAC_HAVE_VERIFY
bool verifyAvailable() { return true; }

verify::Verification verifyClip(const std::string& robot_arg, const std::string& urdf, const Robot& robot,
                                const ClipResult& r, const VerifySettings& s, double friction) {
  if (r.steps() == 0) throw std::runtime_error("nothing to simulate: the output has no steps");
  const formats::RobotFiles files = formats::readRobotFiles(robot_arg, urdf);
  formats::MjcfOptions mo;
  mo.joint_limits = true;
  mo.floor = true;
  mo.soles = formats::mjcfSoles(files.config);
  const std::string mjcf = formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), mo);
  verify::ReplayOptions o;
  o.pd_bandwidth = s.pd_bandwidth;
  o.pd_leg_bandwidth = s.pd_leg_bandwidth;
  o.timestep = s.sim_timestep;
  o.slip_limit = s.slip_limit;
  o.contact_timeconst = s.contact_timeconst;
  o.friction = friction;
  verify::Verification v;
  v.simulator = verify::simulatorVersion();
  v.filtered = verify::replay(robot, mjcf, {r.rate, &r.q, &r.v, &r.tau}, o);
  v.filtered_agreement = verify::copAgreement(v.filtered.series, r.zmp_output);
  if (r.reference_q.rows() == r.steps()) {
    v.has_reference = true;
    v.reference = verify::replay(robot, mjcf, {r.rate, &r.reference_q, &r.reference_v, &r.reference_tau}, o);
    v.reference_agreement = verify::copAgreement(v.reference.series, r.zmp_reference);
  }
  return v;
}
#else
bool verifyAvailable() { return false; }

verify::Verification verifyClip(const std::string&, const std::string&, const Robot&, const ClipResult&,
                                const VerifySettings&, double) {
  throw std::runtime_error("this mrac was built without MuJoCo (-DMRAC_WITH_MUJOCO=OFF): no simulation");
}
#endif

std::string verificationLine(const verify::Verification& v) {
  auto one = [](const verify::ReplayResult& r) {
    std::string s = verify::replayVerdictName(r.verdict);
    if (!r.reasons.empty() && r.verdict != verify::ReplayVerdict::Stands) s += " (" + r.reasons.front() + ")";
    return s;
  };
  std::string line = "MuJoCo: filtered " + one(v.filtered);
  if (v.has_reference) line += "; unfiltered reference " + one(v.reference);
  return line;
}

}  // namespace mrac::tool
