// mrac inspect: describe a robot (config or directory).
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "mrac/com.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/zmp.hpp"

namespace mrac::tool {

namespace {
struct InspectOptions {
  std::string target = MRAC_DEFAULT_ROBOT;
  std::string urdf;
};

int run_inspect(const InspectOptions& o) {
  try {
    const Robot robot = formats::loadRobot(o.target, o.urdf);
    const Model& m = robot.model;
    Data d(m);
    const VecX& q = robot.standing_q;
    const Vec3 com = centerOfMass(m, d, q);
    const VecX zero = VecX::Zero(m.nv);
    const ZmpResult z = computedZmp(m, d, q, zero, zero);
    updateFramePlacements(m, d);
    std::printf("robot        %s (%s)\n", m.name.c_str(), formats::robotConfigPath(o.target).c_str());
    std::printf("urdf         %s\n", m.source.c_str());
    std::printf("base link    %s\n", m.body_name[0].c_str());
    std::printf("mass         %.3f kg\n", m.total_mass);
    std::printf("DoF          %d actuated + 6 floating base (nq %d, nv %d), %d bodies, %zu frames\n", m.nj, m.nq, m.nv,
                m.nb, m.frames.size());
    std::printf("standing     CoM (%.4f, %.4f, %.4f) m\n", com.x(), com.y(), com.z());
    if (z.supported)
      std::printf("standing ZMP (%.4f, %.4f, 0) m, normal force %.2f N\n", z.p.x(), z.p.y(), z.f_net(5));
    else
      std::printf("standing ZMP undefined (normal force %.3f N)\n", z.f_net(5));
    for (int s = 0; s < 2; ++s) {
      const Pose sole = d.oMf[robot.feet[s].sole_frame];
      std::printf("%-12s sole at (%.4f, %.4f, %.4f), %zu leg joints\n", s == kRight ? "right foot" : "left foot",
                  sole.p.x(), sole.p.y(), sole.p.z(), robot.feet[s].leg_joints.size());
    }
    std::printf("capsules     %zu (%zu pairs checked)\n", robot.capsules.size(), robot.capsule_pairs.size());
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "mrac inspect: " << e.what() << "\n";
    return kBadInput;
  }
}
}  // namespace

void setup_inspect(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<InspectOptions>();
  CLI::App* sub = app.add_subcommand("inspect", "Describe a robot: mass, DoF, standing CoM and ZMP");
  sub->add_option("target", opt->target, "Robot directory or config JSON (default: the bundled ASIMO-class robot)");
  sub->add_option("--urdf", opt->urdf, "Use this URDF instead of the one the config names");
  sub->footer("Examples:\n  mrac inspect\n  mrac inspect models/h1\n  mrac inspect models/talos/talos.json");
  sub->callback([opt, &exit_code]() { exit_code = run_inspect(*opt); });
}

}  // namespace mrac::tool
