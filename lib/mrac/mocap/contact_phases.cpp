#include "mrac/mocap/contact_phases.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <stdexcept>

namespace mrac {

void ContactOptions::validate() const {
  auto positive = [](double x) { return x > 0 && std::isfinite(x); };
  auto bad = [](const char* what, const char* why) {
    throw std::invalid_argument(std::string("ContactOptions::") + what + " " + why);
  };
  if (!positive(land_height) || !positive(lift_height)) bad("land_height/lift_height", "must be positive and finite");
  if (!(land_height < lift_height)) bad("land_height", "must be below lift_height (the hysteresis)");
  if (!positive(land_speed) || !positive(lift_speed)) bad("land_speed/lift_speed", "must be positive and finite");
  if (!(land_speed < lift_speed)) bad("land_speed", "must be below lift_speed (the hysteresis)");
  if (!(min_stance >= 0 && std::isfinite(min_stance)) || !(min_swing >= 0 && std::isfinite(min_swing)))
    bad("min_stance/min_swing", "must be non-negative and finite");
  if (!(ground_quantile >= 0 && ground_quantile < 1)) bad("ground_quantile", "must be in [0, 1)");
  if (!(ground_window > 0 && std::isfinite(ground_window))) bad("ground_window", "must be positive and finite");
  if (!(ground_slope >= 0 && std::isfinite(ground_slope))) bad("ground_slope", "must be non-negative and finite");
}

bool ContactSchedule::stance(int foot, int frame) const {
  const auto& p = phases[static_cast<size_t>(foot)];
  const auto it = std::upper_bound(p.begin(), p.end(), frame, [](int f, const ContactPhase& c) { return f < c.end; });
  return it != p.end() && it->stance;
}

int ContactSchedule::steps(int foot) const {
  int n = 0;
  for (const ContactPhase& c : phases[static_cast<size_t>(foot)]) n += !c.stance;
  return n;
}

int ContactSchedule::flightFrames() const {
  int n = 0;
  for (const ContactPhase& p : flightPhases()) n += p.end - p.begin;
  return n;
}

std::vector<ContactPhase> ContactSchedule::flightPhases() const {
  // The intersection of the two feet's swing phases (each list is sorted and covers [0, frames)).
  std::vector<ContactPhase> out;
  const auto& a = phases[0];
  const auto& b = phases[1];
  size_t i = 0, k = 0;
  while (i < a.size() && k < b.size()) {
    const int lo = std::max(a[i].begin, b[k].begin), hi = std::min(a[i].end, b[k].end);
    if (!a[i].stance && !b[k].stance && lo < hi) {
      if (!out.empty() && out.back().end == lo)
        out.back().end = hi;
      else
        out.push_back({lo, hi, false});
    }
    (a[i].end < b[k].end ? i : k)++;
  }
  return out;
}

namespace {

double quantile(std::vector<double> x, double q) {
  if (x.empty()) return 0.0;
  const size_t k = std::min(x.size() - 1, static_cast<size_t>(std::floor(q * static_cast<double>(x.size()))));
  std::nth_element(x.begin(), x.begin() + static_cast<long>(k), x.end());
  return x[k];
}

// Heights above the point's ground level and horizontal speeds (central differences over ±k frames,
// one-sided at the ends). The ground level under the point: the lowest height within ±W of the frame
// (mocap floors slope: CMU 07_05's rises 5 cm over its 4 m walk), at most the clip's quantile + D (a
// foot held up for longer than W is not standing on air).
void heightsAndSpeeds(const std::vector<Vec3>& p, double rate, const ContactOptions& o, std::vector<double>& h,
                      std::vector<double>& s, double* ground) {
  const int n = static_cast<int>(p.size());
  std::vector<double> z(p.size());
  for (int f = 0; f < n; ++f) z[f] = p[f].z();
  *ground = quantile(z, o.ground_quantile);
  const int k = std::max(1, static_cast<int>(std::lround(0.02 * rate)));
  const int w = std::max(1, static_cast<int>(std::lround(o.ground_window * rate)));
  h.resize(p.size());
  s.resize(p.size());
  std::deque<int> low;  // indices of increasing z within the window (the sliding minimum)
  int next = 0;
  for (int f = 0; f < n; ++f) {
    for (; next < n && next <= f + w; ++next) {
      while (!low.empty() && z[low.back()] >= z[next]) low.pop_back();
      low.push_back(next);
    }
    while (low.front() < f - w) low.pop_front();
    h[f] = z[f] - std::min(z[low.front()], *ground + o.ground_slope);
    const int a = std::max(0, f - k), b = std::min(n - 1, f + k);
    s[f] = b > a ? std::hypot(p[b].x() - p[a].x(), p[b].y() - p[a].y()) * rate / (b - a) : 0.0;
  }
}

// Phases from a per-frame state.
std::vector<ContactPhase> runs(const std::vector<char>& stance) {
  std::vector<ContactPhase> out;
  for (int f = 0; f < static_cast<int>(stance.size()); ++f) {
    if (out.empty() || out.back().stance != (stance[f] != 0))
      out.push_back({f, f + 1, stance[f] != 0});
    else
      out.back().end = f + 1;
  }
  return out;
}

// Merges inner phases shorter than their minimum, the shortest first: a flicker of one frame goes
// before a genuine short step is considered.
void enforceDurations(std::vector<ContactPhase>& p, int min_stance, int min_swing) {
  for (;;) {
    int worst = -1, worst_len = 0;
    for (int i = 1; i + 1 < static_cast<int>(p.size()); ++i) {
      const int len = p[i].end - p[i].begin;
      if (len < (p[i].stance ? min_stance : min_swing) && (worst < 0 || len < worst_len)) worst = i, worst_len = len;
    }
    if (worst < 0) return;
    // The short phase takes its neighbours' state: the three become one phase.
    p[worst - 1].end = p[worst + 1].end;
    p.erase(p.begin() + worst, p.begin() + worst + 2);
  }
}

}  // namespace

ContactSchedule detectContacts(const std::array<FootTrack, 2>& feet, double rate, const ContactOptions& o) {
  o.validate();
  if (!(rate > 0 && std::isfinite(rate))) throw std::invalid_argument("detectContacts: the rate must be positive");
  const size_t n = feet[0].heel.size();
  for (const FootTrack& t : feet)
    if (t.heel.size() != n || t.toe.size() != n)
      throw std::invalid_argument("detectContacts: every heel and toe track must have one point per frame");
  ContactSchedule out;
  out.rate = rate;
  out.frames = static_cast<int>(n);
  const int min_stance = static_cast<int>(std::lround(o.min_stance * rate));
  const int min_swing = static_cast<int>(std::lround(o.min_swing * rate));
  std::vector<double> hh, sh, ht, st;
  for (int s = 0; s < 2; ++s) {
    if (n == 0) continue;
    double g_toe = 0;
    heightsAndSpeeds(feet[s].heel, rate, o, hh, sh, &out.ground[s]);
    heightsAndSpeeds(feet[s].toe, rate, o, ht, st, &g_toe);
    auto low = [&](size_t f) {
      return (hh[f] < o.land_height && sh[f] < o.land_speed) || (ht[f] < o.land_height && st[f] < o.land_speed);
    };
    auto high = [&](size_t f) {
      return (hh[f] > o.lift_height || sh[f] > o.lift_speed) && (ht[f] > o.lift_height || st[f] > o.lift_speed);
    };
    std::vector<char> stance(n);
    bool on = low(0);
    for (size_t f = 0; f < n; ++f) {
      if (on && high(f)) on = false;
      if (!on && low(f)) on = true;
      stance[f] = on;
    }
    out.phases[s] = runs(stance);
    enforceDurations(out.phases[s], min_stance, min_swing);
  }
  return out;
}

std::string contactSummary(const ContactSchedule& c) {
  const int r = c.steps(0), l = c.steps(1), flight = c.flightFrames();
  if (r == 0 && l == 0 && flight == 0) return "the actor's feet stay on the ground";
  char b[160];
  std::snprintf(b, sizeof b, "the actor takes %d step%s with the right foot and %d with the left", r, r == 1 ? "" : "s",
                l);
  std::string s = b;
  if (flight > 0) {
    std::snprintf(b, sizeof b, ", %.2f s with both feet off the ground", flight / c.rate);
    s += b;
  }
  return s;
}

}  // namespace mrac
