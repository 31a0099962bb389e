// Contact phases of the actor's feet (issue 12 item 1, lib/mrac/mocap/contact_phases.hpp).
//   - A synthetic walk with a known contact schedule, with marker noise on a sloping floor: the same
//     phases in the same order, each boundary within the frames the thresholds need to see a swing of
//     that shape begin or end (derived below), no flight.
//   - A marker glitch in stance is not a step; a jump is flight of its own length; standing is stance.
//   - The corpus: the Bandai standing clips never step; the CMU walks alternate their feet without
//     flight; the CMU jump (02_04) has its flight.
#include <cmath>
#include <cstdio>
#include <random>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/mocap/contact_phases.hpp"
#include "mrac/mocap/footsteps.hpp"
#include "mrac/mocap/retarget.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {

constexpr double kRate = 120.0;

double minimumJerk(double u) { return u * u * u * (10 - 15 * u + 6 * u * u); }

// A walk: each foot alternates stance (flat on the floor) and a swing of `swing` seconds that lifts
// the foot by `lift` (sin profile) and carries it forward by `stride` (minimum jerk); the left foot
// half a cycle behind the right. The floor rises by `slope` per metre forward; `noise` metres of marker
// jitter. The true schedule in `truth` (swing phases [begin, end) in frames).
struct Walk {
  std::array<FootTrack, 2> feet;
  std::array<std::vector<std::pair<int, int>>, 2> truth;
};
Walk makeWalk(int steps, double stance, double swing, double lift, double stride, double slope, double noise) {
  Walk w;
  std::mt19937 rng(7);
  std::normal_distribution<double> jitter(0.0, noise);
  const double cycle = stance + swing;
  const double duration = (steps + 0.5) * cycle + stance;
  const int n = static_cast<int>(duration * kRate);
  for (int s = 0; s < 2; ++s) {
    const double offset = s == 0 ? 0.0 : 0.5 * cycle;  // the left foot starts its first swing later
    for (int k = 0; k < steps; ++k) {
      const double t0 = offset + stance + k * cycle;
      w.truth[s].push_back(
          {static_cast<int>(std::ceil(t0 * kRate)), static_cast<int>(std::ceil((t0 + swing) * kRate))});
    }
    for (int f = 0; f < n; ++f) {
      const double t = f / kRate;
      double x = 0, z = 0;
      for (int k = 0; k < steps; ++k) {
        const double t0 = offset + stance + k * cycle;
        if (t >= t0 + swing) x += stride;
        if (t >= t0 && t < t0 + swing) {
          const double u = (t - t0) / swing;
          x += stride * minimumJerk(u);
          z = lift * std::sin(M_PI * u);
        }
      }
      const double y = s == 0 ? -0.1 : 0.1, floor = slope * x;
      auto noisy = [&](Vec3 p) { return Vec3(p.x() + jitter(rng), p.y() + jitter(rng), p.z() + jitter(rng)); };
      w.feet[s].heel.push_back(noisy(Vec3(x, y, floor + 0.08 + z)));  // the ankle joint, 8 cm above the floor
      w.feet[s].toe.push_back(noisy(Vec3(x + 0.18, y, floor + 0.02 + z)));
    }
  }
  return w;
}

}  // namespace

TEST(ContactPhases, SyntheticWalkOnASlopingFloor) {
  const double stance = 0.6, swing = 0.4, lift = 0.08, stride = 0.6;
  const Walk w = makeWalk(5, stance, swing, lift, stride, 0.02, 0.001);
  const ContactOptions o;
  const ContactSchedule c = detectContacts(w.feet, kRate, o);
  // How late a lift-off and how early a landing can be seen, for this swing (u = time / swing):
  // speed 30 u²(1−u)² · stride / swing and height lift · sin(π u), both symmetric in u. A lift-off is
  // seen once both points are over h_lift or faster than s_lift, a landing once one is under h_land and
  // slower than s_land: the smallest u where speed > s_lift or height > h_lift, and likewise with h_land, s_land.
  auto firstU = [&](double h, double v) {
    for (double u = 0; u < 0.5; u += 1e-4)
      if (30 * u * u * (1 - u) * (1 - u) * stride / swing > v || lift * std::sin(M_PI * u) > h) return u;
    return 0.5;
  };
  const int late = static_cast<int>(std::ceil(firstU(o.lift_height, o.lift_speed) * swing * kRate)) + 2;
  const int early = static_cast<int>(std::ceil(firstU(o.land_height, o.land_speed) * swing * kRate)) + 2;
  std::printf("lift-off seen up to %d frames late, a landing up to %d early; %s\n", late, early,
              contactSummary(c).c_str());
  for (int s = 0; s < 2; ++s) {
    std::vector<std::pair<int, int>> seen;
    for (const ContactPhase& p : c.phases[s])
      if (!p.stance) seen.push_back({p.begin, p.end});
    ASSERT_EQ(seen.size(), w.truth[s].size()) << "foot " << s;
    for (size_t k = 0; k < seen.size(); ++k) {
      EXPECT_GE(seen[k].first, w.truth[s][k].first) << s << " step " << k;
      EXPECT_LE(seen[k].first, w.truth[s][k].first + late) << s << " step " << k;
      EXPECT_LE(seen[k].second, w.truth[s][k].second) << s << " step " << k;
      EXPECT_GE(seen[k].second, w.truth[s][k].second - early) << s << " step " << k;
    }
    EXPECT_TRUE(c.phases[s].front().stance && c.phases[s].back().stance);
  }
  EXPECT_EQ(c.flightFrames(), 0);
  EXPECT_EQ(c.steps(0), 5);
  EXPECT_TRUE(c.stance(0, 0));
  EXPECT_FALSE(c.stance(0, w.truth[0][0].first + late));
}

TEST(ContactPhases, AGlitchIsNotAStepAndAJumpIsFlight) {
  // Standing 2 s with 2 mm of jitter, a one-frame 6 cm marker glitch on the right heel and toe at 1 s.
  Walk w = makeWalk(0, 2.0, 0.4, 0.08, 0.6, 0.0, 0.002);
  const int g = static_cast<int>(kRate);
  w.feet[0].heel[g].z() += 0.06;
  w.feet[0].toe[g].z() += 0.06;
  ContactSchedule c = detectContacts(w.feet, kRate);
  EXPECT_EQ(contactSummary(c), "the actor's feet stay on the ground");
  for (int s = 0; s < 2; ++s) EXPECT_EQ(c.phases[s].size(), 1u) << s;
  // Both feet up by 25 cm for 0.4 s from 1.0 s: a jump (flight), the same length on both.
  for (int s = 0; s < 2; ++s)
    for (int f = 0; f < static_cast<int>(w.feet[s].heel.size()); ++f) {
      const double t = f / kRate;
      const double z = t >= 1.0 && t < 1.4 ? 0.25 * std::sin(M_PI * (t - 1.0) / 0.4) : 0.0;
      w.feet[s].heel[f].z() += z;
      w.feet[s].toe[f].z() += z;
    }
  c = detectContacts(w.feet, kRate);
  std::printf("%s\n", contactSummary(c).c_str());
  EXPECT_EQ(c.steps(0), 1);
  EXPECT_EQ(c.steps(1), 1);
  const double flight = c.flightFrames() / kRate;
  EXPECT_GT(flight, 0.25);  // the feet above 5 cm: sin > 0.2, all but the first and last 0.026 s
  EXPECT_LE(flight, 0.4);
  // One flight phase, within the jump, counted frame by frame as the intersection of both swings.
  const std::vector<ContactPhase> jumps = c.flightPhases();
  ASSERT_EQ(jumps.size(), 1u);
  EXPECT_GE(jumps[0].begin / kRate, 1.0);
  EXPECT_LE(jumps[0].end / kRate, 1.4 + 1e-9);
  EXPECT_EQ(jumps[0].end - jumps[0].begin, c.flightFrames());
  int both_up = 0;
  for (int f = 0; f < c.frames; ++f) both_up += !c.stance(0, f) && !c.stance(1, f);
  EXPECT_EQ(both_up, c.flightFrames());
}

TEST(ContactPhases, BadInputsAreRefused) {
  ContactOptions o;
  o.land_height = 0.06;  // above lift_height
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = ContactOptions();
  o.min_swing = NAN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  std::array<FootTrack, 2> feet;
  feet[0].heel.resize(3);
  EXPECT_THROW(detectContacts(feet, kRate), std::invalid_argument);  // tracks of different lengths
  feet = {};
  EXPECT_THROW(detectContacts(feet, 0.0), std::invalid_argument);
  const ContactSchedule empty = detectContacts(feet, kRate);
  EXPECT_EQ(empty.frames, 0);
  EXPECT_FALSE(empty.stance(0, 0));
}

TEST(ContactPhases, CorpusClips) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  struct Clip {
    const char* file;
    const char* asf;
    int min_steps;  // per foot; 0: the feet stay on the ground
    double max_flight, min_flight;  // s
  };
  const Clip clips[] = {
      {"mocap/bandai/dataset-1_bow_normal_001.bvh", nullptr, 0, 0.0, 0.0},
      {"mocap/bandai/dataset-2_raise-up-both-hands_normal_001.bvh", nullptr, 0, 0.0, 0.0},
      {"mocap/bandai/dataset-2_wave-right-hand_normal_001.bvh", nullptr, 0, 0.0, 0.0},
      {"mocap/cmu-bvh/02_01.bvh", nullptr, 3, 0.1, 0.0},  // walk
      {"mocap/cmu-asfamc/07_05-walk.amc", "mocap/cmu-asfamc/07-walk.asf", 3, 0.1, 0.0},
      {"mocap/cmu-bvh/02_04.bvh", nullptr, 2, 1.0, 0.4},  // jump
  };
  for (const Clip& k : clips) {
    formats::ClipReadOptions ro;
    if (k.asf) ro.asf = corpus + "/" + k.asf;
    const LandmarkMotion lm = retarget(formats::readClip(corpus + "/" + k.file, ro), robot);
    const ContactSchedule& c = lm.actor_contacts;
    const double flight = c.flightFrames() / c.rate;
    std::printf("%-55s %s\n", k.file, contactSummary(c).c_str());
    EXPECT_EQ(c.frames, static_cast<int>(lm.frames.size())) << k.file;
    if (k.min_steps == 0) {
      EXPECT_EQ(c.steps(0) + c.steps(1), 0) << k.file;
    } else {
      EXPECT_GE(c.steps(0), k.min_steps) << k.file;
      EXPECT_GE(c.steps(1), k.min_steps) << k.file;
    }
    EXPECT_LE(flight, k.max_flight) << k.file;
    EXPECT_GE(flight, k.min_flight) << k.file;
  }
}

// --- Footstep retargeting (mocap/footsteps.hpp) -------------------------------------------------

namespace {
// What every plan must satisfy: the sole fixed and flat on the ground through each stance (drift 0),
// one foothold per stance phase, never below the ground, continuous where phases meet (no frame-to-frame
// jump larger than the actor's own sole moves plus `slack`), the clearance reached at mid-swing.
void checkPlan(const FootPlan& plan, const LandmarkMotion& lm, const FootstepOptions& o, double slack,
               const std::string& what) {
  const ContactSchedule& c = lm.actor_contacts;
  for (int s = 0; s < 2; ++s) {
    SCOPED_TRACE(what + (s == 0 ? " right" : " left"));
    int stance_phases = 0;
    for (const ContactPhase& p : c.phases[s]) stance_phases += p.stance;
    ASSERT_EQ(static_cast<int>(plan.holds[s].size()), stance_phases);
    double drift = 0, below = 0, jump = 0, actor_jump = 0;
    for (const Foothold& h : plan.holds[s]) {
      EXPECT_EQ(h.p.z(), 0.0);
      for (int f = h.begin; f < h.end; ++f) {
        drift = std::max(drift, (plan.sole[s][f].p - h.p).norm());
        EXPECT_TRUE(plan.stance[s][f]);
        EXPECT_NEAR(plan.sole[s][f].R(2, 2), 1.0, 1e-15);  // flat
      }
    }
    const Landmark ankle = s == 0 ? Landmark::RAnkle : Landmark::LAnkle;
    for (size_t f = 0; f < plan.sole[s].size(); ++f) {
      below = std::min(below, plan.sole[s][f].p.z());
      if (f == 0) continue;
      jump = std::max(jump, (plan.sole[s][f].p - plan.sole[s][f - 1].p).norm());
      actor_jump = std::max(
          actor_jump,
          (lm.frames[f].p[static_cast<size_t>(ankle)] - lm.frames[f - 1].p[static_cast<size_t>(ankle)]).norm());
    }
    std::printf(
        "%s %s: %zu footholds, stance drift %.1e m, largest step between frames %.2f cm (the actor's "
        "ankle %.2f cm), reach up to %.2f of the leg, %d frames beyond\n",
        what.c_str(), s == 0 ? "right" : "left", plan.holds[s].size(), drift, 100 * jump, 100 * actor_jump,
        plan.max_reach[s], plan.unreachable_frames[s]);
    EXPECT_EQ(drift, 0.0);  // below 1 mm: exactly 0 by construction
    EXPECT_GE(below, 0.0);
    EXPECT_LE(jump, actor_jump + slack);
  }
  // The bump's peak on the frame nearest mid-swing: 4σ(1 − σ) ≥ 0.99 for swings of 12 frames or more.
  if (c.steps(0) + c.steps(1) > 0) EXPECT_GE(plan.min_swing_peak, 0.99 * o.clearance);
}
}  // namespace

// A synthetic walk (the contact test's, landmarks built from its tracks at robot scale 1): footholds
// at the mean of each stance, swings from one to the next, the actor's lift kept where it clears more
// than the bump.
TEST(Footsteps, SyntheticWalkHasFixedFootholdsAndContinuousSwings) {
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  const Walk w = makeWalk(5, 0.6, 0.4, 0.08, 0.6, 0.0, 0.001);  // 8 cm lift, 0.6 m strides, flat floor
  LandmarkMotion lm;
  lm.rate = kRate;
  const int n = static_cast<int>(w.feet[0].heel.size());
  lm.frames.resize(n);
  for (int f = 0; f < n; ++f) {
    LandmarkFrame& fr = lm.frames[f];
    fr.p.fill(Vec3::Zero());
    fr.valid.fill(true);
    for (int s = 0; s < 2; ++s) {
      fr.p[static_cast<size_t>(s == 0 ? Landmark::RAnkle : Landmark::LAnkle)] = w.feet[s].heel[f] + Vec3(0, 0, 0.08);
      fr.p[static_cast<size_t>(s == 0 ? Landmark::RHip : Landmark::LHip)] =
          0.5 * (w.feet[0].heel[f] + w.feet[1].heel[f]) + Vec3(0, s == 0 ? -0.08 : 0.08, 0.6);
    }
  }
  lm.actor_contacts = detectContacts(w.feet, kRate);
  for (int s = 0; s < 2; ++s) {
    lm.actor_foot_yaw[s].assign(n, 0.0);
    lm.robot_leg_length[s] = 0.65;
  }
  const FootstepOptions o;
  const FootPlan plan = planFootsteps(lm, robot, o);
  checkPlan(plan, lm, o, 0.01, "synthetic walk");
  // Each foothold is the mean sole point of its stance: the ankle track on the ground, offset by the
  // robot's sole-from-ankle vector (here in the walk's heading, yaw 0).
  for (int s = 0; s < 2; ++s)
    for (const Foothold& h : plan.holds[s]) {
      Vec3 mean = Vec3::Zero();
      for (int f = h.begin; f < h.end; ++f) mean += w.feet[s].heel[f];
      mean /= h.end - h.begin;
      EXPECT_LT((h.p.head<2>() - mean.head<2>()).norm(), 0.05) << "the robot's sole is near its ankle";
    }
  // Bad inputs.
  LandmarkMotion bad = lm;
  bad.actor_foot_yaw[1].pop_back();
  EXPECT_THROW(planFootsteps(bad, robot), std::invalid_argument);
  bad = lm;
  bad.frames.pop_back();
  EXPECT_THROW(planFootsteps(bad, robot), std::invalid_argument);
  FootstepOptions bo;
  bo.clearance = -0.01;
  EXPECT_THROW(planFootsteps(lm, robot, bo), std::invalid_argument);
  bo = FootstepOptions();
  bo.max_reach = 0;
  EXPECT_THROW(bo.validate(), std::invalid_argument);
}

// The corpus walks and the jump in whole-body mode on the bundled robot: the same properties on real
// clips, and the legs' reach of each foothold.
TEST(Footsteps, CorpusWalks) {
  MRAC_REQUIRE_CORPUS(corpus);
  const Robot robot = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  for (const char* file : {"mocap/cmu-bvh/02_01.bvh", "mocap/cmu-asfamc/07_05-walk.amc", "mocap/cmu-bvh/02_04.bvh"}) {
    formats::ClipReadOptions ro;
    if (std::string(file).find(".amc") != std::string::npos) ro.asf = corpus + "/mocap/cmu-asfamc/07-walk.asf";
    RetargetOptions opt;
    opt.tasks = TaskMode::WholeBody;
    const LandmarkMotion lm = retarget(formats::readClip(corpus + "/" + file, ro), robot, opt);
    const FootstepOptions o;
    const FootPlan plan = planFootsteps(lm, robot, o);
    checkPlan(plan, lm, o, 0.02, file);
    for (int s = 0; s < 2; ++s) EXPECT_GT(plan.leg_length[s], 0.3);
  }
}
