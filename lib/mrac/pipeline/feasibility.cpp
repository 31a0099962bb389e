#include "mrac/pipeline/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mrac {

const char* verdictName(Verdict v) {
  switch (v) {
    case Verdict::FeasibleAsIs: return "feasible_as_is";
    case Verdict::FeasibleAfterFiltering: return "feasible_after_filtering";
    case Verdict::Infeasible: return "infeasible";
  }
  return "?";
}

namespace {
// The support polygon of a step. The count comes from a file (formats/hdf5_reader checks it is an
// integer in [0, 16]); here too anything else (NaN, negative, past the padded columns) is no polygon
// rather than a write past v[].
ConvexPolygon polygonAt(const RunTable& t, const Table& count, int row) {
  Vec2 v[kMaxSupportVertices];
  const double c = count(row, 0);
  const int n = c >= 0 && c <= kMaxSupportVertices && 2 * kMaxSupportVertices <= t.cols ? static_cast<int>(c) : 0;
  for (int k = 0; k < n; ++k) v[k] = Vec2(t(row, 2 * k), t(row, 2 * k + 1));
  return ConvexPolygon::hull(v, n);
}
std::string fmt(double x, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << std::fixed << x;
  return os.str();
}
// A length for a sentence: centimetres with one decimal from 1 cm, millimetres with two significant
// digits below (a small modification must not read "0.0 cm").
std::string lengthText(double m) {
  if (m >= 0.01 || m == 0) return fmt(100 * m, 1) + " cm";
  std::ostringstream os;
  os.precision(2);
  os << 1000 * m << " mm";
  return os.str();
}
bool allFinite(const Table& t) {
  for (double x : t.data)
    if (!std::isfinite(x)) return false;
  return true;
}
// The joints whose `use` is over 1, worst first: the worst kWorst named with their figure, the rest
// counted ("arm_2 190 %, arm_4 146 % and 3 more joints"), so that a reason does not list 30 torques
// (every joint's figure is in the JSON's limit_use). Empty when none is over.
std::string jointsOver(const std::vector<JointUse>& joints, double JointUse::*use, size_t* count,
                       bool (*counts)(const JointUse&) = nullptr) {
  std::vector<const JointUse*> over;
  for (const JointUse& u : joints)
    if (u.*use > 1 + 1e-9 && (!counts || counts(u))) over.push_back(&u);
  *count = over.size();
  std::stable_sort(over.begin(), over.end(), [&](const JointUse* a, const JointUse* b) { return a->*use > b->*use; });
  constexpr size_t kWorst = 3;
  std::string list;
  for (size_t k = 0; k < std::min(kWorst, over.size()); ++k)
    list += (k ? ", " : "") + over[k]->name + " " + fmt(100 * (over[k]->*use), 0) + " %";
  if (over.size() > kWorst)
    list += " and " + std::to_string(over.size() - kWorst) + " more joint" + (over.size() - kWorst > 1 ? "s" : "");
  return list;
}
}  // namespace

void addReferenceTorques(FeasibilityReport& rep, const Model& m, const Eigen::Ref<const VecX>& tau) {
  for (int j = 0; j < m.nj && j < static_cast<int>(rep.joints.size()); ++j)
    if (std::isfinite(m.effort_limit[j]))
      rep.joints[j].reference_torque =
          std::max(rep.joints[j].reference_torque, std::abs(tau(m.jointV(j))) / m.effort_limit[j]);
}

void addReferenceStep(FeasibilityReport& rep, bool supported, double d_shrunk, double d_true, double dt) {
  if (!supported) {  // no ZMP (the reference needs the ground to pull): outside both
    rep.reference_time_outside += dt;
    rep.reference_time_outside_true += dt;
    return;
  }
  if (d_shrunk > 0) rep.reference_time_outside += dt;
  if (d_true > 0) rep.reference_time_outside_true += dt;
  rep.reference_max_excursion = std::max(rep.reference_max_excursion, d_shrunk);
}

void markLost(FeasibilityReport& rep, double lost_at, const std::string& reason) {
  rep.lost = true;
  rep.lost_at = lost_at;
  rep.lost_reason = reason;
  rep.usable_until = 0;  // until a stop says otherwise
  rep.stopped = false;
  if (rep.verdict != Verdict::Infeasible) rep.reasons.clear();
  rep.verdict = Verdict::Infeasible;
  rep.reasons.insert(rep.reasons.begin(),
                     "balance lost at t = " + fmt(lost_at) + " s of " + fmt(rep.reference_duration) + " s: " + reason +
                         " (the reference ZMP is outside the support for " + fmt(rep.reference_time_outside_true) +
                         " s, outside the support shrunk by " + fmt(100 * rep.support_margin, 1) + " cm for " +
                         fmt(rep.reference_time_outside) + " s, up to " + lengthText(rep.reference_max_excursion) +
                         (rep.stepping.used ? " beyond it: this motion cannot be balanced on these footholds)"
                                            : " beyond it: this motion cannot be balanced standing in place)"));
  // What the reference breaks whatever the filter does (it moves only the torso): the torque limits of
  // joints off the legs. The legs' reference torques depend on a ground wrench the filter changes.
  size_t n = 0;
  const std::string over =
      jointsOver(rep.joints, &JointUse::reference_torque, &n, [](const JointUse& u) { return !u.leg; });
  if (n == 0) return;
  const std::string list = n == 1 ? "joint " + over : std::to_string(n) + " joints off the legs (" + over + ")";
  rep.reasons.insert(rep.reasons.begin() + 1,
                     "the reference itself, before any balancing, exceeds the torque limit of " + list +
                         ": at this speed the motion asks more of this robot's joints than they give, balanced or not");
}

namespace {
// A clip brought to rest before its loss (markStopped) whose output was filtered with the preview.
constexpr const char kStoppedPreviewed[] = "the output up to the stop is ";
}  // namespace

void markPreviewed(FeasibilityReport& rep) {
  std::string why = "balanced with the torso preview (beyond the paper, docs/filter.md): the torso moves up to " +
                    lengthText(rep.preview_max_offset) +
                    " ahead of the reference ZMP's excursions (a pendulum of height " +
                    fmt(100 * rep.preview_com_height, 0) + " cm planned over the whole clip), the filter on top";
  if (rep.preview_lost_without_at >= 0)
    why += "; the paper's time-local filter alone lost balance at t = " + fmt(rep.preview_lost_without_at) + " s (" +
           rep.preview_lost_without_reason + ")";
  else if (rep.preview_unloaded_without > 0)
    why += "; the paper's time-local filter alone kept balance but left a foot unloaded for " +
           fmt(rep.preview_unloaded_without) + " s (the ZMP on the support's edge beyond that sole: a " +
           "position-controlled robot tips it), " + fmt(rep.foot_unloaded_time) + " s with the preview";
  rep.reasons.push_back(rep.stopped ? std::string(kStoppedPreviewed) + why : why);
}

void addClearanceReason(FeasibilityReport& rep) {
  if (!(rep.ik_min_capsule_distance < rep.collision_margin - 1e-6) || rep.verdict == Verdict::Infeasible) return;
  // Name the pair (issue 13): which capsules, and when, so the config or the clip can be fixed.
  std::string pair;
  if (rep.ik_min_capsule_index[0] >= 0 && rep.ik_min_capsule_index[1] >= 0) {
    char t[32];
    std::snprintf(t, sizeof t, "%.2f", rep.ik_min_capsule_at);
    pair = " between the capsules of " + rep.ik_min_capsule_links[0] + " and " + rep.ik_min_capsule_links[1] +
           " (collision_capsules[" + std::to_string(rep.ik_min_capsule_index[0]) + "] and [" +
           std::to_string(rep.ik_min_capsule_index[1]) + "]) at t = " + t + " s";
  }
  char cm[32];
  std::snprintf(cm, sizeof cm, "%.2f", rep.ik_min_capsule_distance * 100);
  rep.reasons.push_back(std::string("self-collision clearance fell to ") + cm + " cm" + pair);
}

void markStopped(FeasibilityReport& rep, const FeasibilityReport& lost, double until) {
  rep.reference_duration = lost.reference_duration;
  rep.reference_time_outside = lost.reference_time_outside;
  rep.reference_time_outside_true = lost.reference_time_outside_true;
  rep.reference_max_excursion = lost.reference_max_excursion;
  for (size_t j = 0; j < rep.joints.size() && j < lost.joints.size(); ++j)
    rep.joints[j].reference_torque = std::max(rep.joints[j].reference_torque, lost.joints[j].reference_torque);
  markLost(rep, lost.lost_at, lost.lost_reason);
  rep.usable_until = until;
  rep.stopped = true;
  // The preview's sentence (markPreviewed, before the stop) is about the output brought to rest; said
  // again when markLost cleared it (the output up to the stop was feasible).
  bool said = false;
  for (std::string& s : rep.reasons)
    if (s.rfind("balanced with the torso preview", 0) == 0) s = std::string(kStoppedPreviewed) + s, said = true;
  if (rep.preview_used && !said) markPreviewed(rep);
  rep.reasons.insert(rep.reasons.begin() + 1,
                     "the output follows the clip until t = " + fmt(until) +
                         " s, then comes to rest and returns to standing, balanced: it is safe to play "
                         "to its end, but it is not the whole clip");
}

FeasibilityAccumulator::FeasibilityAccumulator(const Robot& robot, double rate, double margin,
                                               const FeasibilityOptions& o)
    : robot_(robot), options_(o), dt_(1.0 / rate) {
  const Model& m = robot.model;
  FeasibilityReport& rep = rep_;
  rep.rate = rate;
  rep.support_margin = margin;
  rep.joints.resize(m.nj);
  for (int j = 0; j < m.nj; ++j) {
    rep.joints[j].name = m.joint_name[m.bodyOfJoint(j)];
    // Standing at a position bound by design (a finger closed on its stop, a joint with lower = upper).
    if (m.bounded[j] && robot.standing_q.size() == m.nq) {
      const double qs = robot.standing_q(m.jointQ(j)), tol = 1e-6 * std::max(1.0, m.upper[j] - m.lower[j]);
      rep.joints[j].rests_at_limit = std::abs(qs - m.lower[j]) <= tol || std::abs(m.upper[j] - qs) <= tol;
    }
  }
  for (const ResolvedFoot& f : robot.feet)
    for (int j : f.leg_joints) rep.joints[j].leg = true;
  rep.output_min_margin = INFINITY;
}

void FeasibilityAccumulator::add(const ClipResult& r) {
  const Model& m = robot_.model;
  const FeasibilityOptions& o = options_;
  FeasibilityReport& rep = rep_;
  const double dt = dt_;
  const int n = r.steps();
  if (n == 0) return;
  if (rep.steps == 0)
    for (int c = 0; c < r.v.cols; ++c) rep.start_speed = std::max(rep.start_speed, std::abs(r.v(0, c)));
  last_v_ = r.v[n - 1];
  rep.steps += n;
  finite_ =
      finite_ && allFinite(r.q) && allFinite(r.v) && allFinite(r.a) && allFinite(r.tau) && allFinite(r.zmp_output);
  for (int i = 0; i < n; ++i) {
    const ConvexPolygon support = polygonAt(r.support, r.support_count, i);
    const int mode = static_cast<int>(r.mode(i, 0));
    const bool flight = r.flight(i, 0) > 0.5;
    // Reference.
    const double dref = r.reference_distance(i, 0);
    const bool ref_supported = std::isfinite(dref) && r.reference_supported(i, 0) > 0.5;
    const Vec2 pr(r.zmp_reference(i, 0), r.zmp_reference(i, 1));
    addReferenceStep(rep, ref_supported, dref, ref_supported ? support.signedDistance(pr) : INFINITY, dt);
    // Output.
    if (flight) {
      rep.flight_time += dt;
    } else {
      const double f0 = r.foot_force[0](i, 2), f1 = r.foot_force[1](i, 2);
      const bool both = r.stance.rows() > i ? r.stance(i, 0) > 0.5 && r.stance(i, 1) > 0.5 : true;
      if (both && f0 + f1 > 0 && std::min(f0, f1) < o.unloaded_fraction * (f0 + f1)) rep.foot_unloaded_time += dt;
      const Vec2 po(r.zmp_output(i, 0), r.zmp_output(i, 1));
      const double d = support.signedDistance(po);
      rep.output_min_margin = std::min(rep.output_min_margin, -d);
      if (d > o.zmp_tolerance) rep.output_time_outside += dt;
    }
    if (mode == static_cast<int>(FilterMode::Modifying)) rep.modified_time += dt;
    // Longest run of consecutive synchronising steps.
    sync_run_ = mode == static_cast<int>(FilterMode::Synchronising) ? sync_run_ + dt : 0.0;
    rep.longest_synchronisation = std::max(rep.longest_synchronisation, sync_run_);
    rep.max_torso_shift = std::max(rep.max_torso_shift, std::hypot(r.delta(i, 3), r.delta(i, 4)));
    rep.max_torso_rotation = std::max(
        rep.max_torso_rotation,
        std::sqrt(r.delta(i, 0) * r.delta(i, 0) + r.delta(i, 1) * r.delta(i, 1) + r.delta(i, 2) * r.delta(i, 2)));
    rep.max_f_t = std::max(rep.max_f_t, r.f_t_norm(i, 0));
    rep.max_residual_paper = std::max(rep.max_residual_paper, r.residual_paper(i, 0));
    rep.max_residual_exact = std::max(rep.max_residual_exact, r.residual_exact(i, 0));
    const int ds = static_cast<int>(r.distribution_status(i, 0));
    if (ds >= 0 && ds < 6) ++rep.distribution_counts[ds];
    for (int k = 0; k < 2; ++k) {
      const double fz = r.foot_force[k](i, 2);
      if (fz > 1e-9) {
        rep.friction_use[k] =
            std::max(rep.friction_use[k], std::hypot(r.foot_force[k](i, 0), r.foot_force[k](i, 1)) / fz);
        rep.max_yaw_moment[k] = std::max(rep.max_yaw_moment[k], std::abs(r.foot_moment_z[k](i, 0)));
      }
    }
    for (int j = 0; j < m.nj; ++j) {
      JointUse& u = rep.joints[j];
      const double q = r.q(i, m.jointQ(j)), v = r.v(i, m.jointV(j)), tau = r.tau(i, m.jointV(j));
      if (m.bounded[j] && m.upper[j] > m.lower[j]) {
        const double mid = 0.5 * (m.upper[j] + m.lower[j]), half = 0.5 * (m.upper[j] - m.lower[j]);
        u.position = std::max(u.position, std::abs(q - mid) / half);
      }
      if (std::isfinite(m.velocity_limit[j])) u.velocity = std::max(u.velocity, std::abs(v) / m.velocity_limit[j]);
      if (std::isfinite(m.effort_limit[j])) u.torque = std::max(u.torque, std::abs(tau) / m.effort_limit[j]);
    }
    if (r.reference_tau.rows() > i) addReferenceTorques(rep, m, r.reference_tau[i]);
  }
}

FeasibilityReport FeasibilityAccumulator::finish() {
  FeasibilityReport rep = std::move(rep_);
  const FeasibilityOptions& o = options_;
  const double margin = rep.support_margin;
  rep.duration = rep.steps / rep.rate;
  rep.usable_until = rep.duration;
  for (int c = 0; c < last_v_.size(); ++c) rep.end_speed = std::max(rep.end_speed, std::abs(last_v_(c)));
  rep.finite = finite_;
  if (rep.steps == 0) rep.output_min_margin = 0;
  for (JointUse& u : rep.joints) {
    // Resting at its bound is not reaching a limit; going past it still is.
    if (u.rests_at_limit && u.position > 1 + 1e-9) u.rests_at_limit = false;
    if (!u.rests_at_limit) rep.peak.position = std::max(rep.peak.position, u.position);
    rep.peak.velocity = std::max(rep.peak.velocity, u.velocity);
    if (u.torque > rep.peak.torque) {
      rep.peak.torque = u.torque;
      rep.peak.name = u.name;
    }
  }

  // Verdict.
  auto bad = [&](const std::string& why) {
    rep.verdict = Verdict::Infeasible;
    rep.reasons.push_back(why);
  };
  if (!rep.finite) bad("non-finite values in the output trajectory");
  if (rep.flight_time > 0) bad("the motion needs the ground to pull for " + fmt(rep.flight_time) + " s (flight)");
  if (rep.output_time_outside > 0)
    bad("the filtered ZMP leaves the support for " + fmt(rep.output_time_outside) + " s");
  // Per kind, one reason: a single joint as before; several named by their worst kWorst (the rest
  // counted: every joint's figure is in the JSON's limit_use), so that a filter's diverging last
  // steps do not list 30 torques.
  auto overLimits = [&](double JointUse::*use, const std::string& kind) {
    size_t n = 0;
    const std::string list = jointsOver(rep.joints, use, &n);
    if (n == 0) return;
    if (n == 1) {
      const JointUse& u = *std::max_element(rep.joints.begin(), rep.joints.end(),
                                            [&](const JointUse& a, const JointUse& b) { return a.*use < b.*use; });
      const std::string pct = fmt(100 * (u.*use), 0) + " %";
      bad(kind == "torque"     ? "joint " + u.name + " needs " + pct + " of its torque limit"
          : kind == "position" ? "joint " + u.name + " exceeds its position limit (" + pct + " of the range)"
                               : "joint " + u.name + " exceeds its velocity limit (" + pct + ")");
      return;
    }
    bad(std::to_string(n) + " joints exceed their " + kind + " limit: " + list);
  };
  overLimits(&JointUse::position, "position");
  overLimits(&JointUse::velocity, "velocity");
  overLimits(&JointUse::torque, "torque");
  for (int k = 0; k < 2; ++k)
    if (rep.friction_use[k] > o.friction_coefficient)
      bad(std::string(k == 0 ? "right" : "left") + " foot needs a friction coefficient of " +
          fmt(rep.friction_use[k], 2) + " (allowed " + fmt(o.friction_coefficient, 2) + ")");
  if (rep.verdict != Verdict::Infeasible) {
    if (rep.reference_time_outside > 0 || rep.modified_time > 0) {
      rep.verdict = Verdict::FeasibleAfterFiltering;
      rep.reasons.push_back("the reference ZMP leaves the support (shrunk by " + fmt(100 * margin, 1) + " cm) for " +
                            fmt(rep.reference_time_outside) + " s, by up to " +
                            fmt(100 * rep.reference_max_excursion, 1) + " cm; the filter moved the torso by up to " +
                            lengthText(rep.max_torso_shift) +
                            (rep.max_torso_rotation * 180.0 / M_PI >= 0.1
                                 ? " and turned it by up to " + fmt(rep.max_torso_rotation * 180.0 / M_PI, 1) + " deg"
                                 : std::string()));
    } else {
      rep.reasons.push_back("the reference ZMP stays inside the support with its safety margin");
    }
  }
  return rep;
}

FeasibilityReport assessFeasibility(const Robot& robot, const ClipResult& r, double margin,
                                    const FeasibilityOptions& o) {
  FeasibilityAccumulator acc(robot, r.rate, margin, o);
  acc.add(r);
  return acc.finish();
}

}  // namespace mrac
