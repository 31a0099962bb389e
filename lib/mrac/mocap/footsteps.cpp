#include "mrac/mocap/footsteps.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mrac/data.hpp"
#include "mrac/kinematics.hpp"

namespace mrac {

void FootstepOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("footstep options: " + what); };
  if (!(clearance >= 0) || !std::isfinite(clearance)) bad("clearance must be non-negative and finite");
  if (!(max_reach > 0) || !(max_reach <= 1.2)) bad("max_reach must be in (0, 1.2]");
}

namespace {
using Vec2 = Eigen::Vector2d;
constexpr Landmark kAnkle[2] = {Landmark::RAnkle, Landmark::LAnkle};
constexpr Landmark kHip[2] = {Landmark::RHip, Landmark::LHip};

double yawOf(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }
Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
}  // namespace

FootPlan planFootsteps(const LandmarkMotion& motion, const Robot& robot, const FootstepOptions& options) {
  options.validate();
  const int n = static_cast<int>(motion.frames.size());
  const ContactSchedule& c = motion.actor_contacts;
  if (c.frames != n)
    throw std::invalid_argument("planFootsteps: the contact schedule has " + std::to_string(c.frames) +
                                " frames, the landmarks " + std::to_string(n));
  for (int s = 0; s < 2; ++s)
    if (static_cast<int>(motion.actor_foot_yaw[s].size()) != n)
      throw std::invalid_argument("planFootsteps: the actor's foot headings do not match the frames");
  FootPlan plan;
  plan.rate = motion.rate;
  plan.min_swing_peak = INFINITY;
  if (n == 0) return plan;

  // The robot standing: each sole relative to its ankle, in the ankle's yaw frame, and the sole's yaw.
  Data data(robot.model);
  forwardKinematics(robot.model, data, robot.standing_q);
  std::array<Vec3, 2> d;
  std::array<double, 2> yaw0{};
  for (int s = 0; s < 2; ++s) {
    const Pose A = framePlacement(robot.model, data, robot.feet[s].ankle_frame);
    const Pose S = framePlacement(robot.model, data, robot.feet[s].sole_frame);
    yaw0[s] = yawOf(S.R);
    d[s] = rotZ(yawOf(A.R)).transpose() * (S.p - A.p);
    plan.leg_length[s] = motion.robot_leg_length[s];
  }

  for (int s = 0; s < 2; ++s) {
    const std::vector<double>& phi = motion.actor_foot_yaw[s];
    std::vector<Vec3> a(n);
    std::vector<double> psi(n);
    for (int f = 0; f < n; ++f) {
      psi[f] = yaw0[s] + (phi[f] - phi[0]);
      a[f] = motion.frames[f].p[static_cast<size_t>(kAnkle[s])] + rotZ(psi[f]) * d[s];
    }
    std::vector<Pose>& sole = plan.sole[s];
    std::vector<char>& stance = plan.stance[s];
    sole.assign(n, Pose());
    stance.assign(n, 0);
    std::vector<Foothold>& holds = plan.holds[s];
    // Footholds: the stance phases' mean sole point on the ground, the circular mean of the heading.
    for (const ContactPhase& ph : c.phases[s]) {
      if (!ph.stance || ph.end <= ph.begin) continue;
      Foothold h;
      h.begin = ph.begin;
      h.end = ph.end;
      Vec2 xy = Vec2::Zero(), dir = Vec2::Zero();
      for (int f = ph.begin; f < ph.end; ++f) {
        xy += a[f].head<2>();
        dir += Vec2(std::cos(psi[f]), std::sin(psi[f]));
      }
      xy /= ph.end - ph.begin;
      h.p = Vec3(xy.x(), xy.y(), 0.0);
      h.yaw = std::atan2(dir.y(), dir.x());
      // Unwrapped next to the actor's heading in the phase (the swing blends yaws linearly).
      h.yaw = psi[ph.begin] + std::remainder(h.yaw - psi[ph.begin], 2 * M_PI);
      const Vec3 ankle = h.p - rotZ(h.yaw) * d[s];
      const double leg = plan.leg_length[s] > 0 ? plan.leg_length[s] : INFINITY;
      for (int f = ph.begin; f < ph.end; ++f) {
        const double r = (motion.frames[f].p[static_cast<size_t>(kHip[s])] - ankle).norm() / leg;
        h.max_reach = std::max(h.max_reach, r);
        if (r > options.max_reach) ++plan.unreachable_frames[s];
        sole[f] = Pose(rotZ(h.yaw), h.p);
        stance[f] = 1;
      }
      plan.max_reach[s] = std::max(plan.max_reach[s], h.max_reach);
      holds.push_back(h);
    }
    // Swings: the actor's path bent onto the footholds at both ends, with the clearance bump.
    size_t next = 0;  // the first foothold after the current swing
    for (const ContactPhase& ph : c.phases[s]) {
      if (ph.stance || ph.end <= ph.begin) {
        if (ph.stance && ph.end > ph.begin) ++next;
        continue;
      }
      const int b = ph.begin, e = ph.end;
      const bool has_before = next > 0, has_after = next < holds.size();
      // The ends: the footholds, or the actor's own sole where the clip starts or ends in swing.
      const Vec3 a0 = has_before ? a[b - 1] : a[b];
      const Vec3 a1 = has_after ? a[e] : a[e - 1];
      const double psi0 = has_before ? psi[b - 1] : psi[b], psi1 = has_after ? psi[e] : psi[e - 1];
      const Vec3 A = has_before ? holds[next - 1].p : Vec3(a0.x(), a0.y(), 0.0);
      const Vec3 B = has_after ? holds[next].p : Vec3(a1.x(), a1.y(), 0.0);
      const double yA = has_before ? holds[next - 1].yaw : psi0, yB = has_after ? holds[next].yaw : psi1;
      const double len = e - b + 1;
      const bool full = has_before && has_after;
      double peak = 0;
      for (int f = b; f < e; ++f) {
        const double sg = (f - b + 1) / len;
        Vec3 p;
        p.head<2>() = a[f].head<2>() + (1 - sg) * (A - a0).head<2>() + sg * (B - a1).head<2>();
        const double lift = a[f].z() - ((1 - sg) * a0.z() + sg * a1.z());
        // The bump only between two footholds: a swing cut by the clip's start or end has a free end.
        p.z() = std::max({lift, full ? 4 * options.clearance * sg * (1 - sg) : 0.0, 0.0});
        const double yaw = psi[f] + (1 - sg) * (yA - psi0) + sg * (yB - psi1);
        sole[f] = Pose(rotZ(yaw), p);
        peak = std::max(peak, p.z());
      }
      if (full) plan.min_swing_peak = std::min(plan.min_swing_peak, peak);
    }
  }
  if (!std::isfinite(plan.min_swing_peak)) plan.min_swing_peak = 0;
  return plan;
}

}  // namespace mrac
