# lib/: dynamics, IK, filter, force distribution. Eigen only (Ipopt behind one internal file).
add_library(mrac_core
  mrac/spatial.cpp
  mrac/model.cpp
  mrac/configuration.cpp
  mrac/kinematics.cpp
  mrac/jacobian.cpp
  mrac/com.cpp
  mrac/rnea.cpp
  mrac/crba.cpp
  mrac/aba.cpp
  mrac/centroidal.cpp
  mrac/robot.cpp
  mrac/zmp.cpp
  mrac/mocap/landmarks.cpp
  mrac/filter/support_region.cpp
  mrac/filter/torso_motion.cpp
  mrac/filter/synchronisation.cpp
  mrac/filter/force_distribution.cpp
  mrac/filter/force_distribution_ipopt.cpp
  mrac/filter/mrac_filter.cpp
  mrac/pipeline/clip_result.cpp
  mrac/pipeline/feasibility.cpp
  mrac/pipeline/process.cpp
  mrac/verify/replay_result.cpp
  mrac/verify/step_check.cpp
  mrac/mocap/skeleton_motion.cpp
  mrac/mocap/skeleton_kinematics.cpp
  mrac/mocap/retarget.cpp
  mrac/ik/capsule_distance.cpp
  mrac/ik/collision_constraint.cpp
  mrac/ik/qp_active_set.cpp
  mrac/ik/leg_ik.cpp
  mrac/ik/double_support.cpp
  mrac/ik/torso_reference.cpp
  mrac/ik/landmark_resampling.cpp
  mrac/ik/trajectory_smoothing.cpp
  mrac/ik/cclik.cpp
  mrac/ik/solve_ik.cpp
)
add_library(mrac::core ALIAS mrac_core)
target_include_directories(mrac_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrac_core PUBLIC Eigen3::Eigen PRIVATE mrac::warnings mrac::optimise)
# Ipopt only behind lib/mrac/filter/force_distribution_ipopt.cpp (no Ipopt types in any header).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
target_link_libraries(mrac_core PRIVATE PkgConfig::IPOPT)
# LAPACK (dsytrf/dsytrs): the dense symmetric indefinite solver we give Ipopt in place of MUMPS
# (force_distribution_ipopt.cpp); already a dependency of Debian's Ipopt, named here because we call it.
find_package(LAPACK REQUIRED)
target_link_libraries(mrac_core PRIVATE LAPACK::LAPACK)
target_compile_definitions(mrac_core PUBLIC MRAC_VERSION="${PROJECT_VERSION}")

# mrac_verify: replay in MuJoCo (lib/mrac/verify/replay.hpp shows no MuJoCo type).
if(MRAC_WITH_MUJOCO)
  add_library(mrac_verify mrac/verify/mujoco_replay.cpp)
  add_library(mrac::verify ALIAS mrac_verify)
  target_link_libraries(mrac_verify PUBLIC mrac::core PRIVATE mujoco::mujoco mrac::warnings mrac::optimise)
  target_compile_definitions(mrac_verify PUBLIC MRAC_HAVE_VERIFY=1)
endif()
