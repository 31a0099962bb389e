// The MuJoCo-free half of replay.hpp and closed_loop.hpp: names and the CoP agreement statistics.
#include <algorithm>
#include <cmath>

#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::verify {

const char* replayVerdictName(ReplayVerdict v) {
  switch (v) {
    case ReplayVerdict::Stands: return "stands";
    case ReplayVerdict::Tips: return "tips";
    case ReplayVerdict::Slides: return "slides";
    case ReplayVerdict::Falls: return "falls";
  }
  return "?";
}

const char* modificationName(ModificationMode m) { return m == ModificationMode::Paper ? "paper" : "exact"; }

const char* distributionName(DistributionMode d) {
  switch (d) {
    case DistributionMode::Auto: return "auto";
    case DistributionMode::Geometric: return "geometric";
    case DistributionMode::Optimised: return "optimised";
  }
  return "?";
}

CopAgreement copAgreement(const ReplaySeries& s, const Table& zmp, int first_step) {
  std::vector<double> d;
  const int n = std::min(s.time.rows(), zmp.rows());
  for (int k = std::max(first_step, 0); k < n; ++k) {
    const double fz = s.foot_force[0](k, 2) + s.foot_force[1](k, 2);
    if (!(fz > 0) || !std::isfinite(zmp(k, 0)) || !std::isfinite(zmp(k, 1))) continue;
    d.push_back(std::hypot(s.cop(k, 0) - zmp(k, 0), s.cop(k, 1) - zmp(k, 1)));
  }
  CopAgreement a;
  a.samples = static_cast<int>(d.size());
  if (d.empty()) return a;
  std::sort(d.begin(), d.end());
  auto pct = [&](double p) { return d[std::min(d.size() - 1, static_cast<size_t>(p * (d.size() - 1) + 0.5))]; };
  a.median = pct(0.5);
  a.p95 = pct(0.95);
  a.max = d.back();
  return a;
}

}  // namespace mrac::verify
