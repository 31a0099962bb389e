// libFuzzer harness: the robot loading path (docs/robustness.md): robot config JSON and URDF text →
// parseRobotConfig, parseUrdf, buildRobot (compileModel and the config resolved against it).
// Input: the config JSON, a line "%%URDF%%", then the URDF; without that line the whole input is the
// URDF and the config is the bundled models/asimo/asimo.json. ModelError and ConfigError are the
// expected answers to bad input; anything else is a finding.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/urdf_reader.hpp"

namespace {

const std::string& asimoConfig() {
  static const std::string text = [] {
    std::ifstream in(MRAC_MODELS_DIR "/asimo/asimo.json", std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  return text;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  static const std::string kSeparator = "\n%%URDF%%\n";
  const size_t at = input.find(kSeparator);
  const std::string config = at == std::string::npos ? asimoConfig() : input.substr(0, at);
  const std::string urdf = at == std::string::npos ? input : input.substr(at + kSeparator.size());
  try {
    const mrac::RobotConfig c = mrac::formats::parseRobotConfig(config, "fuzz.json");
    mrac::ModelDescription d = mrac::formats::parseUrdf(urdf, "fuzz.urdf");
    const mrac::Robot robot = mrac::buildRobot(std::move(d), c);
    // A robot that builds is usable: a non-finite standing posture or mass would poison every output.
    if (!robot.standing_q.allFinite() || !std::isfinite(robot.model.total_mass)) std::abort();
    mrac::formats::checkSoles(robot);  // what loadRobot does after building
  } catch (const mrac::ModelError&) {
  } catch (const mrac::ConfigError&) {}
  return 0;
}
