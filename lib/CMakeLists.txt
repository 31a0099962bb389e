# lib/: dynamics, IK, filter, force distribution. Eigen only; Ipopt in mrac::optimise below it.

# mrac::optimise: the only Ipopt user (lib/mrac/optimise/foot_zmp_solver.hpp, no Ipopt type in it), a
# leaf below the core (Eigen and header-only types of lib/). Ipopt 3.11 (Debian 12) has the HSL loader
# through which the application may give Ipopt a dense MA27 (optimise::registerDenseMa27); 3.12 and
# later dropped its header: the library then builds without it and Ipopt uses MUMPS (slow on this
# 4-variable problem: configure says so). Before 3.11 is not supported.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(IPOPT_VERSION VERSION_LESS 3.11)
  message(FATAL_ERROR "mrac: Ipopt ${IPOPT_VERSION} found, 3.11 or later needed (Debian: coinor-libipopt-dev)")
endif()
find_file(MRAC_IPOPT_HSL_LOADER_H HSLLoader.h PATHS ${IPOPT_INCLUDE_DIRS} NO_DEFAULT_PATH)
if(IPOPT_VERSION VERSION_LESS 3.12 AND MRAC_IPOPT_HSL_LOADER_H)
  set(_mrac_hsl 1)
  message(STATUS "mrac: Ipopt ${IPOPT_VERSION} with the HSL loader (dense MA27 on the application's request)")
else()
  set(_mrac_hsl 0)
  message(WARNING "mrac: Ipopt ${IPOPT_VERSION} without HSLLoader.h (3.12+): the general force distribution "
                  "uses Ipopt's default linear solver (MUMPS), ~4x slower per solve than the dense MA27 of 3.11")
endif()
add_library(mrac_optimise STATIC mrac/optimise/foot_zmp_solver.cpp)
add_library(mrac::optimise ALIAS mrac_optimise)
set_target_properties(mrac_optimise PROPERTIES EXPORT_NAME optimise)
target_include_directories(mrac_optimise PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The project's warning and build-flag targets are for its own build (not exported): BUILD_INTERFACE.
target_link_libraries(mrac_optimise PUBLIC Eigen3::Eigen
                      PRIVATE PkgConfig::IPOPT $<BUILD_INTERFACE:mrac::warnings> $<BUILD_INTERFACE:mrac::build_flags>)
target_compile_definitions(mrac_optimise PRIVATE MRAC_IPOPT_HSL_LOADER=${_mrac_hsl})
# For mrac --version (tool/version.cpp).
set(MRAC_IPOPT_VERSION "${IPOPT_VERSION}" CACHE INTERNAL "Ipopt version found")
set(MRAC_IPOPT_HSL ${_mrac_hsl} CACHE INTERNAL "Ipopt with the HSL loader (dense MA27)")
if(_mrac_hsl)
  # LAPACK (dsytrf/dsytrs): the dense MA27; already a dependency of Debian's Ipopt, named because we call it.
  find_package(LAPACK REQUIRED)
  target_link_libraries(mrac_optimise PRIVATE LAPACK::LAPACK)
endif()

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
  mrac/mocap/footsteps.cpp
  mrac/filter/support_region.cpp
  mrac/filter/torso_motion.cpp
  mrac/filter/synchronisation.cpp
  mrac/filter/zmp_preview.cpp
  mrac/filter/yaw_friction.cpp
  mrac/filter/force_distribution.cpp
  mrac/filter/force_distribution_optimal.cpp
  mrac/filter/mrac_filter.cpp
  mrac/pipeline/clip_result.cpp
  mrac/pipeline/feasibility.cpp
  mrac/pipeline/process.cpp
  mrac/pipeline/stepping.cpp
  mrac/verify/replay_result.cpp
  mrac/verify/step_check.cpp
  mrac/mocap/skeleton_motion.cpp
  mrac/mocap/skeleton_kinematics.cpp
  mrac/mocap/retarget.cpp
  mrac/mocap/contact_phases.cpp
  mrac/ik/capsule_distance.cpp
  mrac/ik/collision_constraint.cpp
  mrac/ik/qp_active_set.cpp
  mrac/ik/leg_ik.cpp
  mrac/ik/double_support.cpp
  mrac/ik/torso_reference.cpp
  mrac/ik/landmark_resampling.cpp
  mrac/ik/trajectory_smoothing.cpp
  mrac/ik/cclik.cpp
  mrac/ik/ik_settings.cpp
  mrac/ik/solve_ik.cpp
  mrac/ik/stepping_ik.cpp
)
add_library(mrac::core ALIAS mrac_core)
set_target_properties(mrac_core PROPERTIES EXPORT_NAME core)
target_include_directories(mrac_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mrac_core PUBLIC Eigen3::Eigen
                      PRIVATE $<BUILD_INTERFACE:mrac::warnings> $<BUILD_INTERFACE:mrac::build_flags> mrac::optimise)
target_compile_definitions(mrac_core PUBLIC MRAC_VERSION="${PROJECT_VERSION}")
if(MRAC_NATIVE)
  # Eigen's alignment of fixed-size types is part of the ABI (CMakeLists.txt): a program of another
  # project using the installed library must be compiled for the same instruction set.
  target_compile_options(mrac_core INTERFACE $<INSTALL_INTERFACE:-march=native>)
endif()

# mrac_verify: replay in MuJoCo (lib/mrac/verify/replay.hpp shows no MuJoCo type).
if(MRAC_WITH_MUJOCO)
  add_library(mrac_verify mrac/verify/mujoco_replay.cpp)
  add_library(mrac::verify ALIAS mrac_verify)
  set_target_properties(mrac_verify PROPERTIES EXPORT_NAME verify)
  target_link_libraries(mrac_verify PUBLIC mrac::core
                        PRIVATE mujoco::mujoco $<BUILD_INTERFACE:mrac::warnings> $<BUILD_INTERFACE:mrac::build_flags>)
  target_compile_definitions(mrac_verify PUBLIC MRAC_HAVE_VERIFY=1)
endif()
