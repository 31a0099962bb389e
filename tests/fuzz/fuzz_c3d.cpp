// libFuzzer harness: C3D bytes → readC3dBytes (docs/robustness.md). A MocapError is the expected
// answer to bad input; anything else (another exception, a sanitizer report, an allocation past
// libFuzzer's RSS limit, or a result that breaks the C3dMarkers invariants: array sizes, a state per
// point, finite positions, counts that add up) is a finding. The first byte picks the gap length
// (0, 0.1 or 1 s) so interpolation runs over long gaps too. MRAC_FUZZ_VERBOSE=1 build/tests/replay_c3d
// FILE prints what the reader read or refused.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mrac/formats/c3d_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  mrac::formats::C3dReadOptions o;
  static const double gaps[3] = {0.0, 0.1, 1.0};
  o.max_gap_seconds = gaps[size > 0 ? data[0] % 3 : 0];
  static const bool verbose = std::getenv("MRAC_FUZZ_VERBOSE") != nullptr;  // prints what was read or refused
  mrac::formats::C3dMarkers c;
  try {
    c = mrac::formats::readC3dBytes(bytes, "fuzz.c3d", o);
  } catch (const mrac::MocapError& e) {
    if (verbose) std::fprintf(stderr, "  refused: %s\n", e.what());
    return 0;
  }
  if (verbose)
    std::fprintf(stderr, "  read: %s, %d markers, %d frames at %g Hz, %lld interpolated\n",
                 mrac::formats::processorName(c.processor), c.num_markers, c.num_frames, c.rate, c.interpolatedCount());
  using mrac::formats::C3dPoint;
  const size_t n = static_cast<size_t>(c.num_frames) * static_cast<size_t>(c.num_markers);
  if (c.num_markers < 1 || c.num_frames < 0 || c.positions.size() != n || c.state.size() != n ||
      c.labels.size() != static_cast<size_t>(c.num_markers) || c.interpolated.size() != c.labels.size() ||
      c.missing.size() != c.labels.size())
    std::abort();
  if (!(c.rate > 0) || !std::isfinite(c.rate) || !std::isfinite(c.scale) || c.scale == 0 || !(c.metres_per_unit > 0))
    std::abort();
  if (c.last_frame - c.first_frame + 1 != c.num_frames) std::abort();
  long long filled = 0, gone = 0;
  for (size_t k = 0; k < n; ++k) {
    if (c.state[k] != C3dPoint::Missing && c.state[k] != C3dPoint::Measured && c.state[k] != C3dPoint::Interpolated)
      std::abort();
    if (!c.positions[k].allFinite()) std::abort();
    filled += c.state[k] == C3dPoint::Interpolated;
    gone += c.state[k] == C3dPoint::Missing;
  }
  long long missing = 0;
  for (int m : c.missing) missing += m;
  if (filled != c.interpolatedCount() || gone != missing) std::abort();
  return 0;
}
