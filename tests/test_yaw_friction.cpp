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

// Runs an LP oracle of tests/scripts on a CSV; its one line of output is the largest difference (N m).
double oracle(const std::string& py, const char* script, const fs::path& csv) {
  const std::string cmd = py + " " MRAC_SOURCE_DIR "/tests/scripts/" + script + " " + csv.string();
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return INFINITY;
  char buf[512] = {0};
  const bool read = std::fgets(buf, sizeof buf, pipe) != nullptr;
  const int rc = ::pclose(pipe);
  fs::remove(csv);
  EXPECT_EQ(rc, 0) << buf;
  return read && rc == 0 ? std::atof(buf) : INFINITY;
}

// Two soles side by side or toed out, each its own rectangle, loaded with random normal forces at random
// ZMPs on them (up to 5 % beyond), a random net tangential force (up to 1.05 μ f_z) at the net ZMP between them.
struct TwoFeetCase {
  SupportRectangle rect[2];
  double yaw[2], fz[2];
  Vec3 zmp[2], p;
  Vec2 f;
  double mu;
};
TwoFeetCase twoFeetCase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TwoFeetCase c;
  const double heading = M_PI * u(rng), toe = 0.15 * u(rng), width = 0.09 + 0.05 * u(rng);
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? -1.0 : 1.0;
    c.yaw[k] = heading + side * toe;
    c.rect[k].R = yawRotation(c.yaw[k]).topLeftCorner<2, 2>();
    c.rect[k].centre = yawRotation(heading).topLeftCorner<2, 2>() * Vec2(0.02 * u(rng), side * width);
    c.rect[k].half_x = 0.1 + 0.03 * u(rng);
    c.rect[k].half_y = 0.05 + 0.02 * u(rng);
    const Vec2 z =
        c.rect[k].centre + c.rect[k].R * Vec2(1.05 * c.rect[k].half_x * u(rng), 1.05 * c.rect[k].half_y * u(rng));
    c.zmp[k] = Vec3(z.x(), z.y(), 0.0);
    c.fz[k] = 250 + 240 * u(rng);
  }
  if (u(rng) > 0.9) c.fz[u(rng) > 0 ? 1 : 0] = 0.0;  // one foot unloaded (the geometric split's single foot)
  const double eta = c.fz[0] / (c.fz[0] + c.fz[1]);
  c.p = eta * c.zmp[0] + (1 - eta) * c.zmp[1];
  c.mu = 0.5 + 0.3 * u(rng);
  c.f = Vec2(1.05 * c.mu * (c.fz[0] + c.fz[1]) * u(rng), 1.05 * c.mu * (c.fz[0] + c.fz[1]) * u(rng)) * 0.5;
  return c;
}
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

// The two-foot bound (each foot its own rectangle at the loads and ZMPs a distribution gives it, the
// tangential force split freely) against the LP over the eight corners.
TEST(YawFriction, TwoFeetIntervalEqualsTheLinearProgramme) {
  const std::string py = pythonWithScipy();
  if (py.empty()) GTEST_SKIP() << "python3 with scipy not found (Debian: apt-get install python3-scipy)";
  std::mt19937 rng(11);
  const fs::path csv = fs::temp_directory_path() / ("yaw_two_feet_" + std::to_string(::getpid()) + ".csv");
  std::ofstream out(csv);
  out.precision(17);
  out << "cxR,cyR,yawR,XR,YR,fzR,zxR,zyR,cxL,cyL,yawL,XL,YL,fzL,zxL,zyL,fx,fy,px,py,mu,lo,hi,carried\n";
  int empty = 0;
  for (int k = 0; k < 300; ++k) {
    const TwoFeetCase c = twoFeetCase(rng);
    const TwoFootYaw T = twoFootYawInterval(c.rect, c.fz, c.zmp, c.f, c.p, c.mu);
    empty += !T.carried;
    for (int s = 0; s < 2; ++s)
      out << c.rect[s].centre.x() << "," << c.rect[s].centre.y() << "," << c.yaw[s] << "," << c.rect[s].half_x << ","
          << c.rect[s].half_y << "," << c.fz[s] << "," << c.zmp[s].x() << "," << c.zmp[s].y() << ",";
    out << c.f.x() << "," << c.f.y() << "," << c.p.x() << "," << c.p.y() << "," << c.mu << "," << T.lo << "," << T.hi
        << "," << T.carried << "\n";
  }
  out.close();
  EXPECT_GT(empty, 0) << "the cases must include wrenches no vertical moment fits";
  EXPECT_LT(empty, 200) << "and mostly ones it does";
  const double worst = oracle(py, "yaw_two_feet_lp.py", csv);
  std::printf("two feet: largest difference to the LP: %.3e N m (%d of 300 cases carry nothing)\n", worst, empty);
  EXPECT_LT(worst, 1e-6);  // N m, for forces of 10-500 N per foot
}

// The moment shared between the feet: where the η split (the same moment per newton on each foot) asks a foot
// for more than its friction, and the net moment is within the two-foot bound, the new split has every foot
// within its own friction, the same normal forces and ZMPs, and sums to the net wrench.
TEST(YawFriction, AssignedMomentsAreWithinEachFootsFriction) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  FootContact feet[2];
  int changed = 0, tried = 0;
  double worst_sum = 0, worst_excess = 0;
  for (int k = 0; k < 400; ++k) {
    const TwoFeetCase c = twoFeetCase(rng);
    if (!(c.fz[0] > 0) || !(c.fz[1] > 0)) continue;
    const TwoFootYaw T = twoFootYawInterval(c.rect, c.fz, c.zmp, c.f, c.p, c.mu);
    if (!T.carried) continue;
    ++tried;
    const double n_z = T.lo + u01(rng) * (T.hi - T.lo);
    const Vec3 F(c.f.x(), c.f.y(), c.fz[0] + c.fz[1]);
    Vec6 f_net;
    f_net.head<3>() = c.p.cross(F) + Vec3(0, 0, n_z);
    f_net.tail<3>() = F;
    Distribution d;
    d.status = DistributionStatus::Geometric;
    for (int s = 0; s < 2; ++s) {
      feet[s].ankle = Pose(yawRotation(c.yaw[s]), Vec3(c.rect[s].centre.x(), c.rect[s].centre.y(), 0.09));
      const double eta = c.fz[s] / F.z();
      d.foot[s].eta = eta;
      d.foot[s].zmp = c.zmp[s];
      d.foot[s].force = eta * F;
      d.foot[s].moment_z = eta * n_z;
    }
    const Distribution before = d;
    const bool did = assignYawMoment(f_net, c.p, c.rect, c.mu, feet, d);
    changed += did;
    Vec6 sum = d.foot[0].wrench_world() + d.foot[1].wrench_world();
    worst_sum = std::max(worst_sum, (sum - f_net).cwiseAbs().maxCoeff());
    for (int s = 0; s < 2; ++s) {
      EXPECT_EQ(d.foot[s].force.z(), before.foot[s].force.z());
      EXPECT_EQ(d.foot[s].zmp, before.foot[s].zmp);
      const YawInterval I = yawMomentInterval(c.rect[s], d.foot[s].force, d.foot[s].zmp, c.mu);
      const Vec2 fs = c.rect[s].R.transpose() * d.foot[s].force.head<2>();
      const double friction_excess = std::max(std::abs(fs.x()), std::abs(fs.y())) - c.mu * d.foot[s].force.z();
      if (!I.carried) {  // a foot ZMP beyond its rectangle (the case's 5 %): then nothing is carried at all
        EXPECT_FALSE(did);
        continue;
      }
      worst_excess = std::max({worst_excess, friction_excess, I.lo - d.foot[s].moment_z, d.foot[s].moment_z - I.hi});
    }
    if (!did) {
      for (int s = 0; s < 2; ++s) EXPECT_EQ(d.foot[s].force, before.foot[s].force);
    }
  }
  std::printf("assigned: %d of %d cases changed, foot wrenches beyond friction by at most %.2e, sum error %.2e\n",
              changed, tried, worst_excess, worst_sum);
  EXPECT_GT(changed, 20);
  EXPECT_LT(tried - changed, tried);
  EXPECT_LT(worst_excess, 1e-6);
  EXPECT_LT(worst_sum, 1e-9);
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

// A fast turn of the waist (0.45 rad at 2 Hz: 71 rad/s²) asks the feet for more vertical moment than
// friction gives; with the limit every foot's wrench stays within its own sole's friction on every step
// (the two-foot bound, the moment shared between the feet), the output ZMP inside.
TEST(MracFilter, YawMomentIsKeptWithinFriction) {
  const Robot& r = asimo();
  Data d(r.model);
  const std::vector<test::Wave> waves = {{r.model.jointIndex("waist_yaw"), 0.45, 2.0 * M_PI * 2.0, 0.0}};
  const Vec3 torso_amp = Vec3::Zero();
  double violation[2] = {0, 0}, worst_distance = -1, max_turn = 0, worst_sum = 0;
  int limited = 0, assigned = 0;
  for (int with = 0; with < 2; ++with) {
    FilterOptions o;
    o.friction = with ? 0.7 : 0.0;
    MracFilter f(r, o);
    const test::ReferenceStep s0 = test::referenceAt(r, d, waves, torso_amp, 1.0, 0.0);
    f.reset(s0.q, s0.v);
    for (double t = 0; t < 3.0; t += o.dt) {
      const test::ReferenceStep s = test::referenceAt(r, d, waves, torso_amp, 1.0, t);
      const FilterStep& st = f.step(s.q, s.v, s.a);
      ASSERT_FALSE(st.lost) << "at " << t << " s: " << st.lost_reason;
      for (int k = 0; k < 2; ++k) {
        const FootWrench& w = st.distribution.foot[k];
        if (!(w.force.z() > 0)) continue;
        const YawInterval I = yawMomentInterval(f.footRectangle(k), w.force, w.zmp, pyramidFriction(0.7));
        ASSERT_TRUE(I.carried) << "at " << t << " s, foot " << k << " zmp " << w.zmp.transpose() << " f "
                               << w.force.transpose() << " rect c " << f.footRectangle(k).centre.transpose() << " X "
                               << f.footRectangle(k).half_x << " Y " << f.footRectangle(k).half_y;
        violation[with] = std::max(violation[with], std::max(I.lo - w.moment_z, w.moment_z - I.hi));
      }
      const Vec6 sum = st.distribution.foot[0].wrench_world() + st.distribution.foot[1].wrench_world();
      worst_sum = std::max(worst_sum, (sum - st.zmp_output.f_net).cwiseAbs().maxCoeff());
      if (with) {
        limited += st.yaw_limited;
        assigned += st.distribution.yaw_assigned;
        worst_distance = std::max(worst_distance, st.output_distance);
        max_turn = std::max(max_turn, st.delta.head<3>().norm());
      }
    }
  }
  std::printf(
      "a foot's yaw moment beyond its friction: %.2f N m without the limit, %.2e N m with it (%d steps limited, "
      "%d shared between the feet, the torso turned by up to %.3f rad; foot wrenches sum to the net to %.1e)\n",
      violation[0], violation[1], limited, assigned, max_turn, worst_sum);
  EXPECT_GT(violation[0], 5.0);
  EXPECT_LT(violation[1], 1e-6);
  EXPECT_GT(limited, 10);
  EXPECT_LE(worst_distance, 1e-7);
  EXPECT_LT(max_turn, 0.3);
  EXPECT_LT(worst_sum, 1e-6);
}
