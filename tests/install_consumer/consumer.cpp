// Uses the installed mrac libraries: the bundled robot from the installed share folder (the package's
// mrac_SHARE_DIR, and by name through $MRAC_SHARE_DIR when set), then RNEA at its standing posture.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/rnea.hpp"

int main() {
  const std::string share = CONSUMER_SHARE_DIR;
  const mrac::Robot robot = mrac::formats::loadRobot(share + "/models/asimo");
  const mrac::Model& m = robot.model;
  // Held still in the standing posture, the base carries the whole weight: |f_base| = m g.
  mrac::Data data(m);
  const mrac::VecX zero = mrac::VecX::Zero(m.nv);
  const mrac::VecX& tau = mrac::rnea(m, data, robot.standing_q, zero, zero);
  const double weight = m.total_mass * m.gravity.norm(), base_force = tau.segment<3>(3).norm();
  std::printf("consumer: %s, %d DoF, %.2f kg, base force %.4f N (m g = %.4f N), share %s\n", m.name.c_str(), m.nj,
              m.total_mass, base_force, weight, mrac::formats::shareDir().c_str());
  if (!(m.nj > 0 && std::abs(base_force - weight) < 1e-9 * weight)) return 1;
  // With $MRAC_SHARE_DIR set to the installed share folder, the robot by name is the installed one.
  if (const char* env = std::getenv("MRAC_SHARE_DIR"); env && *env) {
    const std::string config = mrac::formats::robotConfigPath("asimo");
    std::printf("consumer: asimo by name is %s\n", config.c_str());
    if (config.compare(0, std::string(env).size(), env) != 0) return 1;
  }
  return 0;
}
