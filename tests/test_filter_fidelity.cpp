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

void feetOf(const Robot& r, double left_forward, FootContact feet[2]) {
  const Model& m = r.model;
  Data d(m);
  forwardKinematics(m, d, r.standing_q);
  for (int s = 0; s < 2; ++s) {
    feet[s].in_contact = true;
    feet[s].ankle = framePlacement(m, d, r.feet[s].ankle_frame);
    feet[s].sole = framePlacement(m, d, r.feet[s].sole_frame);
    if (s == kLeft) {
      feet[s].ankle.p.x() += left_forward;
      feet[s].sole.p.x() += left_forward;
    }
    Vec2 v[8];
    int n = 0;
    for (const auto& c : r.config.feet[s].sole_polygon) v[n++] = feet[s].sole.act(Vec3(c.x(), c.y(), 0)).head<2>();
    feet[s].sole_polygon = ConvexPolygon::hull(v, n);
  }
}
Vec6 sumWrenches(const Distribution& d) { return d.foot[0].wrench_world() + d.foot[1].wrench_world(); }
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

// ---- 5. Every foot ZMP of the geometric split lies on its sole, single-foot branches included.

TEST(ForceDistribution, SingleFootZmpIsClampedToItsSole) {
  FootContact feet[2];
  feetOf(asimo(), 0.0, feet);
  const ConvexPolygon& right = feet[0].sole_polygon;
  double y_min = INFINITY;
  for (int i = 0; i < right.size(); ++i) y_min = std::min(y_min, right.vertex(i).y());
  // (a) single support, the net ZMP 3 cm beside the sole (as the unfiltered reference's can be when
  // its torques are computed); (b) double support, the net ZMP 3 cm outside the right sole's outer
  // edge: the split gives everything to the right foot.
  for (const bool single : {true, false}) {
    FootContact f[2] = {feet[0], feet[1]};
    f[1].in_contact = !single;
    const Vec3 p(0.02, y_min - 0.03, 0.0);
    const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(5, -8, 520), Vec3(0, 0, 0.4));
    Distribution d;
    distributeGeometric(f_net, p, f, d);
    const double outside = right.signedDistance(d.foot[0].zmp.head<2>());
    std::printf("%s: right foot ZMP %.4f m outside its sole (status %s)\n", single ? "single support" : "double support",
                outside, distributionStatusName(d.status));
    EXPECT_LE(outside, 1e-9);
    EXPECT_NE(d.status, DistributionStatus::SingleFoot) << "a clamped split is not the exact single-foot one";
  }
  // (c) double support, a lateral force that puts the roll-free ZMP of eq. 41 beyond the right sole's
  // outer edge, the net ZMP between that edge and the left foot's ZMP: after clamping both foot ZMPs
  // lie on their soles, the net ZMP between them, and the wrenches still sum to the net one (a guard:
  // the old order, clamp after the between test, also got this one right).
  const Vec3 p(0.02, y_min + 0.005, 0.0);
  const Vec6 f_net = wrenchAtWorldOrigin(p, Vec3(0, 700, 520), Vec3(0, 0, 0.4));
  Distribution d;
  distributeGeometric(f_net, p, feet, d);
  const double err = (sumWrenches(d) - f_net).norm();
  std::printf("lateral force: foot ZMPs %.4f, %.4f m outside their soles, wrench sum error %.3g (status %s)\n",
              feet[0].sole_polygon.signedDistance(d.foot[0].zmp.head<2>()),
              feet[1].sole_polygon.signedDistance(d.foot[1].zmp.head<2>()), err, distributionStatusName(d.status));
  for (int s = 0; s < 2; ++s) EXPECT_LE(feet[s].sole_polygon.signedDistance(d.foot[s].zmp.head<2>()), 1e-9) << s;
  EXPECT_LT(err, 1e-9);
}
