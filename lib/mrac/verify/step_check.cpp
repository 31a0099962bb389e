#include "mrac/verify/step_check.hpp"

#include <cstdio>
#include <string>

namespace mrac::verify {
namespace {
std::string ms(double h) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g ms", 1e3 * h);
  return b;
}
}  // namespace

ReplayResult replayWithStepCheck(const std::function<ReplayResult(double)>& simulate, double timestep, double seconds,
                                 double max_steps) {
  ReplayResult best = simulate(timestep);
  std::vector<ReplayResult::StepTrial> trials{{timestep, best.verdict}};
  auto finish = [&](ReplayResult r, bool converged, const std::string& sentence) {
    r.step_check = trials;
    r.step_converged = converged;
    if (!sentence.empty()) r.reasons.push_back(sentence);
    return r;
  };
  if (best.verdict == ReplayVerdict::Stands) return finish(std::move(best), true, "");
  double h = timestep;
  for (int halving = 0; halving < 2; ++halving) {
    const double finer = 0.5 * h;
    if (seconds / finer > max_steps)
      return finish(std::move(best), false,
                    "the verdict was not checked at a " + ms(finer) +
                        " step (too many simulation steps for this clip): "
                        "it may depend on the " +
                        ms(h) + " step");
    ReplayResult next = simulate(finer);
    trials.push_back({finer, next.verdict});
    if (next.verdict == best.verdict) {
      if (halving == 0)
        return finish(std::move(best), true,
                      std::string("the same verdict at half the step (") + ms(finer) + "): not a step artefact");
      return finish(std::move(best), true,
                    std::string("the verdict depends on the simulation step: ") + replayVerdictName(trials[0].verdict) +
                        " at " + ms(trials[0].timestep) + ", " + replayVerdictName(next.verdict) + " at " + ms(h) +
                        " and " + ms(finer) + "; the verdict at " + ms(h) + " is kept (a step of " + ms(h) +
                        " or less suits this robot: --sim-timestep)");
    }
    best = std::move(next);
    h = finer;
  }
  std::string seen;
  for (const auto& t : trials)
    seen += (seen.empty() ? "" : ", ") + std::string(replayVerdictName(t.verdict)) + " at " + ms(t.timestep);
  return finish(std::move(best), false,
                "the verdict did not converge with the simulation step (" + seen +
                    "); the finest step's is kept: try a smaller --sim-timestep");
}

}  // namespace mrac::verify
