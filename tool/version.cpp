#include "version.hpp"

#include <Eigen/Core>

#include "build_commit.hpp"  // generated at build time (build_info.cmake): MRAC_GIT_COMMIT
#include "mrac/formats/share_dir.hpp"
#ifdef MRAC_HAVE_VERIFY
#include "mrac/verify/replay.hpp"
#endif

namespace mrac::tool {

std::string versionText() {
  std::string s = std::string("mrac ") + MRAC_VERSION + " (commit " + MRAC_GIT_COMMIT + ")\n";
  s += std::string("built with ") + MRAC_BUILD_COMPILER + ", " + MRAC_BUILD_TYPE + "\n";
  s += "with Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
       std::to_string(EIGEN_MINOR_VERSION) + ", HDF5 " + MRAC_BUILD_HDF5 + ", Ipopt " + MRAC_BUILD_IPOPT +
       (MRAC_BUILD_IPOPT_HSL ? " (the dense MA27 for the general force distribution)"
                             : " (MUMPS: no HSL loader in this Ipopt, the general distribution ~4x slower)") +
       "\n";
#ifdef MRAC_HAVE_VERIFY
  s += "MuJoCo " + verify::simulatorVersion() + ": mrac verify, --verify and the closed loop available";
#else
  s += "without MuJoCo (-DMRAC_WITH_MUJOCO=OFF): no mrac verify, --verify or closed loop";
#endif
  // Where this mrac found its bundled robots and demo clip (installed, build tree, or the override).
  s += "\nmodels and data in " + formats::shareDir() + " ($MRAC_SHARE_DIR overrides)";
  return s;
}

}  // namespace mrac::tool
