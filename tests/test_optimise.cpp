// mrac::optimise (lib/mrac/optimise/foot_zmp_solver.hpp): the library leaves the process alone (no libc
// symbol of its own, Ipopt's linear solver the program's choice), and the choice changes the general
// force distribution only within the solver's tolerance. This program does not link tests/dense_ma27.cpp
// (tests/CMakeLists.txt): it starts as a program that made no choice.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <string>

#include "filter_fixture.hpp"
#include "mrac/filter/force_distribution_optimal.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/optimise/foot_zmp_solver.hpp"
#include "mrac/rnea.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {
const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}
// Where the process's getrusage, gettimeofday and clock_gettime come from: the C library, whatever
// the program links (the core once defined its own getrusage, which every binary inherited).
std::string definingObject(const char* symbol) {
  void* f = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (!f || !dladdr(f, &info) || !info.dli_fname) return "";
  return info.dli_fname;
}
// A walk of the net ZMP between the feet, one foot ahead of the other (the general case).
struct Walk {
  FootContact feet[2];
  std::vector<Vec3> p;
  std::vector<Vec6> f_net;
  Walk() {
    test::feetOf(asimo(), 0.20, feet);
    for (int i = 0; i < 40; ++i) {
      const double s = i / 39.0;
      const Vec3 zmp(0.03 + 0.14 * s, 0.01 * std::sin(6 * s), 0.0);
      p.push_back(zmp);
      f_net.push_back(wrenchAtWorldOrigin(zmp, Vec3(10 - 8 * s, -5 + 6 * s, 530), Vec3(0, 0, 0.3 - 0.5 * s)));
    }
  }
};
std::vector<Distribution> solveWalk(const Walk& w, int* newton_steps = nullptr) {
  GeneralDistributor g{GeneralDistributor::Options()};
  std::vector<Distribution> out(w.p.size());
  for (size_t i = 0; i < w.p.size(); ++i) {
    EXPECT_TRUE(g.solve(w.f_net[i], w.p[i], w.feet, out[i])) << i;
    if (newton_steps && i > 0) *newton_steps += g.lastIterations() == 0;  // 0 Ipopt iterations
  }
  return out;
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define MRAC_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MRAC_TEST_ASAN 1
#endif
#endif

TEST(Optimise, NoLibcSymbolOfItsOwn) {
#ifdef MRAC_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer's interceptors (clock_gettime, times) are linked into the program itself: "
                  "checked in the normal build";
#endif
  Dl_info self{};
  ASSERT_TRUE(dladdr(reinterpret_cast<void*>(&definingObject), &self) && self.dli_fname);
  const std::string program = self.dli_fname;  // this program, with every static library of the project
  for (const char* s : {"getrusage", "gettimeofday", "clock_gettime", "clock", "times"}) {
    const std::string where = definingObject(s);
    EXPECT_FALSE(where.empty()) << s;
    EXPECT_NE(where, program) << s << " is defined by the program (a project library), not the C library";
    EXPECT_TRUE(where.find("libc.so") != std::string::npos || where.find("vdso") != std::string::npos)
        << s << " comes from '" << where << "'";
  }
}

// Without a choice Ipopt uses MUMPS; registerDenseMa27 is the program's choice; the walk's foot ZMPs
// agree to well within the solver's tolerance either way (the same optimum, two factorisations).
TEST(Optimise, DenseMa27IsTheProgramsChoiceAndChangesNothingBeyondTolerance) {
  const Walk w;
  {
    const GeneralDistributor g{GeneralDistributor::Options()};
    ASSERT_STREQ(g.linearSolver(), "mumps") << "an MA27 was available before this program chose one";
  }
  const std::vector<Distribution> mumps = solveWalk(w);
  ASSERT_TRUE(optimise::registerDenseMa27());
  ASSERT_TRUE(optimise::registerDenseMa27()) << "once or twice: the same";
  {
    const GeneralDistributor g{GeneralDistributor::Options()};
    ASSERT_STREQ(g.linearSolver(), "ma27");
  }
  const std::vector<Distribution> dense = solveWalk(w);
  for (size_t i = 0; i < w.p.size(); ++i)
    for (int s = 0; s < 2; ++s) {
      EXPECT_LT((dense[i].foot[s].zmp - mumps[i].foot[s].zmp).norm(), 1e-6) << i << " " << s;
      EXPECT_LT((dense[i].foot[s].force - mumps[i].foot[s].force).norm(), 1e-3) << i << " " << s;  // N, of 530
    }
}

// The warm start (Newton on the previous step's active set, else Ipopt from the previous primal-dual
// solution with a small μ) finds the optimum a cold start from the sole centres finds, within the
// solver's tolerance.
TEST(Optimise, WarmStartChangesNothingBeyondTolerance) {
  optimise::registerDenseMa27();  // the choice of the other programs (either solver would do here)
  const Walk w;
  int newton = 0;
  const std::vector<Distribution> warm = solveWalk(w, &newton);
  EXPECT_GE(newton, 30) << "of 39 warm steps: most are Newton steps on the previous active set, without Ipopt";
  GeneralDistributor g{GeneralDistributor::Options()};
  for (size_t i = 0; i < w.p.size(); ++i) {
    g.resetWarmStart();
    Distribution cold;
    ASSERT_TRUE(g.solve(w.f_net[i], w.p[i], w.feet, cold)) << i;
    for (int s = 0; s < 2; ++s) EXPECT_LT((warm[i].foot[s].zmp - cold.foot[s].zmp).norm(), 1e-5) << i << " " << s;
    // Ipopt's tol (1e-10) still leaves microns along the objective's flat directions (a cold start
    // needs up to ~18 iterations there): the positions agree to the 1e-5 m of test_filter's
    // Ipopt-vs-geometric check, and the warm point is never the worse one.
    const Vec3 zw[2] = {warm[i].foot[0].zmp, warm[i].foot[1].zmp}, zc[2] = {cold.foot[0].zmp, cold.foot[1].zmp};
    EXPECT_LE(ankleTorqueObjective(w.f_net[i], w.p[i], w.feet, zw, 1, 1),
              ankleTorqueObjective(w.f_net[i], w.p[i], w.feet, zc, 1, 1) + 1e-7)
        << i;  // N·m, of ~24
  }
}
