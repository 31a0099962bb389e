#include "verify_clip.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "flag_bounds.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/verify/step_check.hpp"

namespace mrac::tool {

void addVerifyFlags(CLI::App* sub, VerifySettings& s) {
  // Ranges and reasons: docs/cli.md (flag_bounds.hpp).
  sub->add_option("--pd-bandwidth", s.pd_bandwidth, "Simulation: joint PD bandwidth of the upper body [Hz]")
      ->capture_default_str()
      ->check(bounded(0.1, 100, "Hz", "a slower PD does not follow the motion at all",
                      "a stiffer PD is unstable at the simulation step"));
  sub->add_option("--pd-leg-bandwidth", s.pd_leg_bandwidth,
                  "Simulation: joint PD bandwidth of the legs, on the inertia they carry [Hz]")
      ->capture_default_str()
      ->check(bounded(0.1, 100, "Hz", "a slower PD does not hold the legs up",
                      "a stiffer PD is unstable at the simulation step"));
  sub->add_option("--sim-timestep", s.sim_timestep, "Simulation time step [s]")
      ->capture_default_str()
      ->check(
          bounded(1e-5, 0.002, "s",
                  "a smaller step multiplies the simulation time (1e-9 s would take days for a clip, and below 2e-12 s "
                  "the count of steps per control step overflows)",
                  "MuJoCo's sole contacts are unstable with larger steps (its own default is 0.002 s)"));
  sub->add_flag("--sim-step-check,!--no-sim-step-check", s.sim_step_check,
                "Simulation: recheck a verdict other than \"stands\" at half the step (and a quarter if they differ)")
      ->capture_default_str();
  sub->add_option("--sim-contact-timeconst", s.contact_timeconst,
                  "Simulation: time constant of the sole contacts (MuJoCo solref) [s]")
      ->capture_default_str()
      ->check(bounded(1e-4, 0.1, "s",
                      "MuJoCo needs at least two simulation steps (and stiffer soles are not simulated faithfully)",
                      "a softer contact lets the feet sink into the floor"));
  sub->add_option("--slip-limit", s.slip_limit, "Simulation: foot slip beyond this is sliding [m]")
      ->capture_default_str()
      ->check(bounded(1e-4, 1, "m", "a tenth of a millimetre is below the simulation's contact noise",
                      "a metre of slip is not standing"));
}

FilterOptions recordedFilterOptions(const std::string& parameters_json) {
  FilterOptions f;
  if (parameters_json.empty()) return f;
  nlohmann::json p;
  try {
    p = nlohmann::json::parse(parameters_json);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("the recorded parameters are not JSON: ") + e.what());
  }
  if (!p.is_object()) return f;
  f.support_margin = p.value("margin", f.support_margin);
  const std::string mod = p.value("modification", std::string("exact"));
  f.modification = mod == "paper" ? ModificationMode::Paper : ModificationMode::Exact;
  const std::string dist = p.value("distribution", std::string("auto"));
  f.distribution = dist == "geometric"   ? DistributionMode::Geometric
                   : dist == "optimised" ? DistributionMode::Optimised
                                         : DistributionMode::Auto;
  if (p.value("yaw_limit", std::string("off")) == "on") f.friction = p.value("friction", 0.7);
  return f;
}

namespace {
std::string fixed(double x, int prec) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, x);
  return b;
}
}  // namespace

#ifdef MRAC_HAVE_VERIFY
bool verifyAvailable() { return true; }

namespace {
// A replay of `seconds` of motion at --sim-timestep: refused past kMaxSimulationSteps, before it starts
// (BoundRefused: a usage error, exit 2, as every bounded flag).
void checkSimulationSteps(double seconds, double timestep) {
  const double steps = seconds / timestep;
  if (steps > kMaxSimulationSteps)
    throw BoundRefused(boundText(seconds) + " s of motion at --sim-timestep " + boundText(timestep) + " s is " +
                       boundText(steps) + " simulation steps, over the ceiling of " + boundText(kMaxSimulationSteps) +
                       " per replay (about 0.13 ms each): raise --sim-timestep");
}

verify::ReplayOptions replayOptions(const VerifySettings& s, double friction) {
  verify::ReplayOptions o;
  o.pd_bandwidth = s.pd_bandwidth;
  o.pd_leg_bandwidth = s.pd_leg_bandwidth;
  o.timestep = s.sim_timestep;
  o.slip_limit = s.slip_limit;
  o.contact_timeconst = s.contact_timeconst;
  o.friction = friction;
  return o;
}

// The simulation model written from the robot's files (the same as the oracle tests use).
std::string simulationMjcf(const std::string& robot_arg, const std::string& urdf) {
  const formats::RobotFiles files = formats::readRobotFiles(robot_arg, urdf);
  formats::MjcfOptions mo;
  mo.joint_limits = true;
  mo.floor = true;
  mo.soles = formats::mjcfSoles(files.config);
  return formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), mo);
}
}  // namespace

verify::Verification verifyClip(const std::string& robot_arg, const std::string& urdf, const Robot& robot,
                                const ClipResult& r, const VerifySettings& s, double friction) {
  if (r.steps() == 0) throw std::runtime_error("nothing to simulate: the output has no steps");
  checkSimulationSteps(r.steps() / r.rate, s.sim_timestep);
  const std::string mjcf = simulationMjcf(robot_arg, urdf);
  const verify::ReplayOptions o = replayOptions(s, friction);
  verify::Verification v;
  v.simulator = verify::simulatorVersion();
  const double seconds = r.steps() / r.rate + o.settle;
  auto replay = [&](const verify::ReplayInput& in) {
    auto at = [&](double h) {
      verify::ReplayOptions oh = o;
      oh.timestep = h;
      return verify::replay(robot, mjcf, in, oh);
    };
    if (!s.sim_step_check) return at(o.timestep);
    return verify::replayWithStepCheck(at, o.timestep, seconds, kMaxSimulationSteps);
  };
  // A stepping output replays with its stance schedule: only standing feet are judged (walks, slides, falls).
  const Table* stance = r.stance.rows() == r.steps() && r.steps() > 0 ? &r.stance : nullptr;
  v.filtered = replay({r.rate, &r.q, &r.v, &r.tau, stance});
  v.filtered_agreement = verify::copAgreement(v.filtered.series, r.zmp_output);
  if (r.reference_q.rows() == r.steps()) {
    v.has_reference = true;
    v.reference = replay({r.rate, &r.reference_q, &r.reference_v, &r.reference_tau, stance});
    v.reference_agreement = verify::copAgreement(v.reference.series, r.zmp_reference);
  }
  return v;
}

verify::ClosedLoopResult closedLoopClip(const std::string& robot_arg, const std::string& urdf, const Robot& robot,
                                        const ClipResult& r, const FilterOptions& filter, const VerifySettings& s,
                                        double control_rate, double friction) {
  const int T = r.reference_q.rows();
  if (T == 0 || r.reference_v.rows() != T)
    throw std::runtime_error(
        "no reference trajectory in this file (written before mrac recorded it): nothing to close the loop on");
  checkSimulationSteps(T / r.rate, s.sim_timestep);
  Table a_fd;
  const Table* a = &r.reference_a;
  std::string note;
  if (r.reference_a.rows() != T) {  // an older file: q̈ = central difference of q̇ (one-sided at the ends)
    a_fd = Table(r.reference_v.cols);
    VecX row(r.reference_v.cols);
    for (int k = 0; k < T; ++k) {
      const int k0 = std::max(k - 1, 0), k1 = std::min(k + 1, T - 1);
      for (int c = 0; c < row.size(); ++c)
        row(c) = k1 > k0 ? (r.reference_v(k1, c) - r.reference_v(k0, c)) * r.rate / (k1 - k0) : 0.0;
      a_fd.append(row);
    }
    a = &a_fd;
    note =
        "this file has no reference/a (written before mrac recorded it): the reference acceleration is the central "
        "difference of reference/v";
  }
  verify::ClosedLoopOptions o;
  o.sim = replayOptions(s, friction);
  o.control_rate = control_rate;
  o.filter = filter;
  verify::ClosedLoopResult c = verify::closedLoopReplay(
      robot, simulationMjcf(robot_arg, urdf),
      {r.rate, &r.reference_q, &r.reference_v, a, r.preview.rows() == T ? &r.preview : nullptr}, o);
  c.note = note;
  return c;
}
#else
bool verifyAvailable() { return false; }

verify::Verification verifyClip(const std::string&, const std::string&, const Robot&, const ClipResult&,
                                const VerifySettings&, double) {
  throw std::runtime_error("this mrac was built without MuJoCo (-DMRAC_WITH_MUJOCO=OFF): no simulation");
}

verify::ClosedLoopResult closedLoopClip(const std::string&, const std::string&, const Robot&, const ClipResult&,
                                        const FilterOptions&, const VerifySettings&, double, double) {
  throw std::runtime_error("this mrac was built without MuJoCo (-DMRAC_WITH_MUJOCO=OFF): no simulation");
}
#endif

std::string verificationLine(const verify::Verification& v) {
  auto one = [](const verify::ReplayResult& r) {
    const bool walks = r.verdict == verify::ReplayVerdict::Stands && r.stepping && r.landings > 0;
    std::string s = walks ? "walks the clip (" + std::to_string(r.landings) + " landings)"
                          : std::string(verify::replayVerdictName(r.verdict));
    if (!r.reasons.empty() && r.verdict != verify::ReplayVerdict::Stands) s += " (" + r.reasons.front() + ")";
    return s;
  };
  std::string line = "MuJoCo: filtered " + one(v.filtered);
  if (v.has_reference) line += "; unfiltered reference " + one(v.reference);
  return line;
}

std::string replayScope(const verify::Verification& v, const FeasibilityReport& r, double rate) {
  const double simulated = v.filtered.steps / rate, output = v.filtered.trajectory_steps / rate;
  std::string s = "simulated " + fixed(simulated, 3) + " s of the " + fixed(output, 3) + " s output";
  if (simulated < output - 0.5 / rate) s += " (the replay stops where the robot fell)";
  if (r.lost && r.stopped)
    s += "; the output follows the clip until " + fixed(r.usable_until, 3) +
         " s, then comes to rest: the clip past it (balance is lost at " + fixed(r.lost_at, 3) + " s of " +
         fixed(r.reference_duration, 3) + " s) was not simulated";
  else if (r.lost)
    s += "; the output ends where balance was lost (" + fixed(r.lost_at, 3) + " s of " +
         fixed(r.reference_duration, 3) + " s): the rest of the clip was not simulated";
  return s;
}

std::string closedLoopLine(const verify::ClosedLoopResult& c) {
  const verify::ReplayResult& r = c.replay;
  std::string s =
      std::string("MuJoCo closed loop at ") + fixed(c.control_rate, 0) + " Hz: " + verify::replayVerdictName(r.verdict);
  if (!r.reasons.empty() && r.verdict != verify::ReplayVerdict::Stands) s += " (" + r.reasons.front() + ")";
  s += "; CoP vs modified ZMP median " + fixed(100 * c.output_agreement.median, 3) + " cm, 95th percentile " +
       fixed(100 * c.output_agreement.p95, 3) + " cm; vs desired-motion ZMP median " +
       fixed(100 * c.reference_agreement.median, 3) + " cm, 95th percentile " +
       fixed(100 * c.reference_agreement.p95, 3) + " cm";
  return s;
}

}  // namespace mrac::tool
