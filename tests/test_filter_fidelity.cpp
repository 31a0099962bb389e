// Filter fidelity (issue 11, item 3): regression tests for what a reading of the filter against the
// paper found. Each test names the quantity it measures; docs/filter.md has the numbers before and
// after each fix.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "filter_fixture.hpp"
#include "mrac/filter/force_distribution_optimal.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/filter/synchronisation.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/rnea.hpp"
#include "mrac/zmp.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {
const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}
}  // namespace

// ---- 4. A support margin of half the foot or more is refused.

TEST(FilterOptionsValidation, MarginOfHalfTheFootIsRefused) {
  const Robot& r = asimo();
  double width = INFINITY;  // the bundled robot's soles are rectangles
  for (int s = 0; s < 2; ++s) {
    Vec2 lo = r.config.feet[s].sole_polygon[0], hi = lo;
    for (const auto& v : r.config.feet[s].sole_polygon) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    width = std::min({width, hi.x() - lo.x(), hi.y() - lo.y()});
  }
  FilterOptions o;
  o.support_margin = 0.5 * width;
  try {
    MracFilter f(r, o);
    ADD_FAILURE() << "a margin of half the foot (" << o.support_margin << " m) was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    std::printf("%s\n", msg.c_str());
    EXPECT_NE(msg.find("support_margin"), std::string::npos) << msg;
    std::ostringstream w;
    w << width;
    EXPECT_NE(msg.find(w.str()), std::string::npos) << "the message gives the foot size: " << msg;
  }
  o.support_margin = 0.5 * width - 1e-3;
  EXPECT_NO_THROW(MracFilter(r, o));
  o.support_margin = -0.01;
  EXPECT_THROW(MracFilter(r, o), std::invalid_argument);
}
