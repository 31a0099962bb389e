// Linked into every test program (tests/CMakeLists.txt, mrac_add_test) but test_optimise: the test
// programs, like the `mrac` CLI (tool/main.cpp), choose the dense MA27 for Ipopt
// (optimise::registerDenseMa27), so that the general force distribution runs as in the tool.
#include "mrac/optimise/foot_zmp_solver.hpp"

namespace {
[[maybe_unused]] const bool kDenseMa27 = mrac::optimise::registerDenseMa27();
}
