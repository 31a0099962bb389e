// `mrac verify`: the filtered motion replayed in MuJoCo with real contacts (docs/verify.md).
#include <cmath>
#include <cstdio>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/mjcf_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/verify/replay.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {

std::string simulationMjcf(const std::string& robot_dir) {
  const formats::RobotFiles files = formats::readRobotFiles(robot_dir);
  formats::MjcfOptions opt;
  opt.joint_limits = true;
  opt.floor = true;
  opt.soles = formats::mjcfSoles(files.config);
  return formats::writeMjcf(formats::configuredDescription(files.urdf, files.config), opt);
}

struct Replays {
  ClipOutput out;
  verify::ReplayResult filtered, reference;
};

Replays runAndReplay(const Robot& robot, const std::string& mjcf, const std::string& clip, double speed) {
  Replays r;
  PipelineOptions o;
  o.speed = speed;
  if (getenv("SMOOTH")) o.ik.landmark_smoothing = atof(getenv("SMOOTH"));
  r.out = processMotion(robot, formats::readClip(clip), o);
  const ClipResult& c = r.out.result;
  verify::ReplayOptions ro;
  if (getenv("CT")) ro.contact_timeconst = atof(getenv("CT"));
  if (getenv("LEGBW")) ro.pd_leg_bandwidth = atof(getenv("LEGBW"));
  if (getenv("BW")) ro.pd_bandwidth = atof(getenv("BW"));
  if (getenv("DT")) ro.timestep = atof(getenv("DT"));
  r.filtered = verify::replay(robot, mjcf, {c.rate, &c.q, &c.v, &c.tau}, ro);
  r.reference = verify::replay(robot, mjcf, {c.rate, &c.reference_q, &c.reference_v, &c.reference_tau}, ro);
  const auto af = verify::copAgreement(r.filtered.series, c.zmp_output);
  const auto ar = verify::copAgreement(r.reference.series, c.zmp_reference);
  for (const auto* p : {&r.filtered, &r.reference}) {
    std::printf("[ verify   ] %-45s x%.3f %-9s %-7s steps %d/%d slip %.2f/%.2f cm notflat %.2f/%.2f s base err %.3f track %.3f torque %.2f (%.2f s) %.2fs wall\n",
                clip.substr(clip.rfind('/') + 1).c_str(), speed, p == &r.filtered ? "filtered" : "reference",
                verify::replayVerdictName(p->verdict), p->steps, p->trajectory_steps, 100 * p->max_slip[0],
                100 * p->max_slip[1], p->not_flat_time[0], p->not_flat_time[1], p->max_base_error,
                p->max_tracking_error, p->max_torque_use, p->saturated_time, p->wall_seconds);
    for (const auto& s : p->reasons) std::printf("              %s\n", s.c_str());
  }
  std::printf("              CoP vs ZMP: filtered median %.2f p95 %.2f max %.2f cm; reference median %.2f p95 %.2f cm\n",
              100 * af.median, 100 * af.p95, 100 * af.max, 100 * ar.median, 100 * ar.p95);
  return r;
}

}  // namespace

TEST(Verify, DemoClipStands) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const Replays r = runAndReplay(robot, mjcf, MRAC_DATA_DIR "/demo_reach_wave.bvh", 1.0);
  EXPECT_EQ(r.filtered.verdict, verify::ReplayVerdict::Stands);
}

TEST(Verify, StandingCorpusClips) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  for (const char* clip : {"dataset-2_wave-right-hand_normal_001.bvh", "dataset-2_raise-up-both-hands_normal_001.bvh",
                           "dataset-1_bow_normal_001.bvh"})
    for (double s : {1.0, 1.5, 2.0}) runAndReplay(robot, mjcf, corpus + "/mocap/bandai/" + clip, s);
}

TEST(Verify, DISABLED_Debug) {
  const std::string clip = getenv("CLIP");
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const std::string mjcf = simulationMjcf(MRAC_MODELS_DIR "/asimo");
  const Replays r = runAndReplay(robot, mjcf, clip, atof(getenv("SPEED")));
  const auto& S = r.filtered.series;
  const auto& c = r.out.result;
  for (int k = 0; k < S.time.rows(); k += 4)
    std::printf("t %.3f corners %g %g fz %.0f %.0f cop %.3f %.3f zmp %.3f %.3f footcop R %.3f %.3f L %.3f %.3f  ref foot zmp R %.3f %.3f fz %.0f L %.3f %.3f fz %.0f tilt %.4f\n", S.time(k, 0), S.corners[0](k, 0),
                S.corners[1](k, 0), S.foot_force[0](k, 2), S.foot_force[1](k, 2), S.cop(k, 0), S.cop(k, 1),
                c.zmp_output(k, 0), c.zmp_output(k, 1), S.foot_cop[0](k, 0), S.foot_cop[0](k, 1), S.foot_cop[1](k, 0),
                S.foot_cop[1](k, 1), c.foot_zmp[0](k, 0), c.foot_zmp[0](k, 1), c.foot_force[0](k, 2), c.foot_zmp[1](k, 0),
                c.foot_zmp[1](k, 1), c.foot_force[1](k, 2), S.base_tilt(k, 0));
}
