// The yaw moment friction carries (lib/mrac/filter/yaw_friction.hpp): the closed form against linear
// programmes over the corner forces (SciPy's HiGHS, tests/scripts/yaw_lp.py), the inscribed rectangle,
// and the filter keeping a fast torso turn's ground wrench within it (docs/filter.md "The yaw moment").
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/filter/yaw_friction.hpp"
#include "mrac/formats/robot_loader.hpp"

using namespace mrac;
namespace fs = std::filesystem;

namespace {
const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

std::string pythonWithScipy() {
  for (const char* py : {"/usr/bin/python3", "python3"})
    if (std::system((std::string(py) + " -c 'import scipy.optimize' > /dev/null 2>&1").c_str()) == 0) return py;
  return "";
}

Mat3 yawRotation(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }
}  // namespace

TEST(YawFriction, IntervalEqualsTheLinearProgrammeOverTheCorners) {
  const std::string py = pythonWithScipy();
  if (py.empty()) GTEST_SKIP() << "python3 with scipy not found (Debian: apt-get install python3-scipy)";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const fs::path csv = fs::temp_directory_path() / ("yaw_lp_" + std::to_string(::getpid()) + ".csv");
  std::ofstream out(csv);
  out.precision(17);
  out << "cx,cy,yaw,X,Y,px,py,fx,fy,fz,mu,lo,hi,carried\n";
  int empty = 0;
  for (int k = 0; k < 300; ++k) {
    SupportRectangle r;
    const double yaw = M_PI * u(rng);
    r.R = yawRotation(yaw).topLeftCorner<2, 2>();
    r.centre = Vec2(0.1 * u(rng), 0.1 * u(rng));
    r.half_x = 0.08 + 0.05 * u(rng);
    r.half_y = 0.06 + 0.04 * u(rng);
    const double mu = 0.5 + 0.3 * u(rng), fz = 300 + 250 * u(rng);
    // The ZMP up to 10 % beyond the rectangle, the tangential force up to 1.1 μ f_z per axis: no vertical moment fits
    // when either is beyond (the interval is empty then only).
    const Vec2 p = r.centre + r.R * Vec2(1.1 * r.half_x * u(rng), 1.1 * r.half_y * u(rng));
    const Vec2 ft = r.R * Vec2(1.1 * mu * fz * u(rng), 1.1 * mu * fz * u(rng));
    const Vec3 f(ft.x(), ft.y(), fz);
    const YawInterval I = yawMomentInterval(r, f, Vec3(p.x(), p.y(), 0.0), mu);
    empty += !I.carried;
    out << r.centre.x() << "," << r.centre.y() << "," << yaw << "," << r.half_x << "," << r.half_y << "," << p.x()
        << "," << p.y() << "," << f.x() << "," << f.y() << "," << f.z() << "," << mu << "," << I.lo << "," << I.hi
        << "," << I.carried << "\n";
  }
  out.close();
  EXPECT_GT(empty, 0) << "the cases must include wrenches no vertical moment fits";
  EXPECT_LT(empty, 200) << "and mostly ones it does";
  const std::string cmd = py + " " MRAC_SOURCE_DIR "/tests/scripts/yaw_lp.py " + csv.string();
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[256] = {0};
  const bool read = std::fgets(buf, sizeof buf, pipe) != nullptr;
  const int rc = ::pclose(pipe);
  fs::remove(csv);
  ASSERT_EQ(rc, 0) << buf;
  ASSERT_TRUE(read);
  const double worst = std::atof(buf);
  std::printf("largest difference to the LP: %.3e N m\n", worst);
  EXPECT_LT(worst, 1e-7);  // N m, for forces of 50-550 N (measured: see docs/filter.md)
}

TEST(YawFriction, InscribedRectangleOfTwoFeetAndOfATrapezoid) {
  // Two side-by-side rectangles: their hull is the rectangle itself.
  const Vec2 feet[8] = {{0.13, -0.2}, {0.13, -0.08}, {-0.09, -0.08}, {-0.09, -0.2},
                        {0.13, 0.08}, {0.13, 0.2},   {-0.09, 0.2},   {-0.09, 0.08}};
  const ConvexPolygon two = ConvexPolygon::hull(feet, 8);
  const SupportRectangle r = inscribedRectangle(two, Mat3::Identity());
  EXPECT_NEAR(r.centre.x(), 0.02, 1e-12);
  EXPECT_NEAR(r.centre.y(), 0.0, 1e-12);
  EXPECT_NEAR(r.half_x, 0.11, 1e-12);
  EXPECT_NEAR(r.half_y, 0.2, 1e-12);
  // A trapezoid (G1's sole), yawed: every corner inside, and 0.1 % more puts one outside.
  const double yaw = 0.6;
  const Mat3 R = yawRotation(yaw);
  Vec2 trap[4] = {{0.12, -0.03}, {0.12, 0.03}, {-0.05, 0.025}, {-0.05, -0.025}};
  for (Vec2& v : trap) v = R.topLeftCorner<2, 2>() * v;
  const ConvexPolygon t = ConvexPolygon::hull(trap, 4);
  const SupportRectangle q = inscribedRectangle(t, R);
  bool outside_when_larger = false;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Vec2 corner = q.centre + q.R * Vec2(sx * q.half_x, sy * q.half_y);
      EXPECT_TRUE(t.contains(corner, 1e-9));
      outside_when_larger |= !t.contains(q.centre + q.R * Vec2(sx * q.half_x, sy * q.half_y) * 1.001, 1e-9);
    }
  EXPECT_TRUE(outside_when_larger);
  EXPECT_GT(q.half_x, 0.07);
  EXPECT_GT(q.half_y, 0.02);
}

// A fast turn of the waist (0.55 rad at 2 Hz: 87 rad/s²) asks the feet for more vertical moment than
// friction gives; with the limit the output's ground wrench stays within it on every step, its ZMP inside.
TEST(MracFilter, YawMomentIsKeptWithinFriction) {
  const Robot& r = asimo();
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("waist_yaw"), 0.55, 2.0 * M_PI * 2.0, 0.0}};
  const Vec3 torso_amp = Vec3::Zero();
  double violation[2] = {0, 0}, worst_distance = -1, max_turn = 0;
  int limited = 0;
  for (int with = 0; with < 2; ++with) {
    FilterOptions o;
    o.friction = with ? 0.7 : 0.0;
    MracFilter f(r, o);
    const test::ReferenceStep s0 = test::referenceAt(r, d, waves, torso_amp, 1.0, 0.0);
    f.reset(s0.q, s0.v);
    const SupportRectangle rect = inscribedRectangle(f.support(), Mat3::Identity());
    for (double t = 0; t < 3.0; t += o.dt) {
      const test::ReferenceStep s = test::referenceAt(r, d, waves, torso_amp, 1.0, t);
      const FilterStep& st = f.step(s.q, s.v, s.a);
      ASSERT_FALSE(st.lost) << "at " << t << " s: " << st.lost_reason;
      const Vec6& w = st.zmp_output.f_net;
      const YawInterval I = yawMomentInterval(rect, w.tail<3>(), st.zmp_output.p, 0.7);
      const double n_z = verticalMomentAbout(w, st.zmp_output.p);
      ASSERT_TRUE(I.carried) << "at " << t << " s";
      violation[with] = std::max(violation[with], std::max(I.lo - n_z, n_z - I.hi));
      if (with) {
        limited += st.yaw_limited;
        worst_distance = std::max(worst_distance, st.output_distance);
        max_turn = std::max(max_turn, st.delta.head<3>().norm());
      }
    }
  }
  std::printf(
      "yaw moment beyond friction: %.2f N m without the limit, %.2e N m with it (%d steps limited, the torso "
      "turned by up to %.3f rad)\n",
      violation[0], violation[1], limited, max_turn);
  EXPECT_GT(violation[0], 5.0);
  EXPECT_LT(violation[1], 1e-6);
  EXPECT_GT(limited, 10);
  EXPECT_LE(worst_distance, 1e-7);
  EXPECT_LT(max_turn, 0.3);
}
