cmake_minimum_required(VERSION 3.20)
project(mrac VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

# Release by default: the dynamics core is only meaningful optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MRAC_BUILD_TESTS "Build the mrac test suite" ON)
option(MRAC_BUILD_BENCH "Build the mrac benchmarks (Google Benchmark)" ON)
option(MRAC_WITH_MUJOCO "Use MuJoCo: `mrac verify` (simulated replay) and the independent oracle of the tests" ON)
option(MRAC_NATIVE "Optimise for the build machine (-march=native)" OFF)
option(MRAC_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh)" OFF)
option(MRAC_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; implies MRAC_SANITIZE)" OFF)
option(MRAC_WERROR "Treat the project's warnings as errors (CI: scripts/gcc.sh)" OFF)
set(MRAC_CORPUS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/corpus" CACHE PATH
    "Third-party test corpus (mocap clips, robot URDFs); tests that need it skip when absent")
set(MRAC_ROBOT_PATH_DEFAULT "${MRAC_CORPUS_DIR}/robots" CACHE STRING
    "Folders (colon-separated) searched for package://PACKAGE/PATH robot URDFs after $MRAC_ROBOT_PATH")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)  # the install layout (bin/, lib/, include/, share/): also what share_dir.cpp looks for

add_library(mrac_warnings INTERFACE)
add_library(mrac::warnings ALIAS mrac_warnings)
target_compile_options(mrac_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
if(MRAC_WERROR)
  target_compile_options(mrac_warnings INTERFACE -Werror)
endif()

# Build flags every target agrees on (none of its own today: MRAC_NATIVE and the sanitizers below apply
# to every target through add_compile_options). mrac::optimise is the Ipopt library (lib/CMakeLists.txt).
add_library(mrac_build_flags INTERFACE)
add_library(mrac::build_flags ALIAS mrac_build_flags)
if(MRAC_NATIVE)
  # For every target, not only the core: Eigen's alignment of fixed-size types (Mat6: 16 bytes with
  # SSE2, 32 with AVX) is part of the ABI, so all code sharing Model/Data/Robot must agree.
  add_compile_options(-march=native)
endif()

# Sanitizers (docs/robustness.md): every target, so that the code the harnesses and tests reach is
# instrumented; UB is fatal (-fno-sanitize-recover) so a finding cannot scroll by unnoticed.
if(MRAC_SANITIZE OR MRAC_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MRAC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MRAC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage feedback for libFuzzer in every object; only the harness executables link libFuzzer itself.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# MuJoCo: `mrac verify` (behind lib/mrac/verify/mujoco_replay.cpp), the tests' independent oracle and
# the benchmark peer.
if(MRAC_WITH_MUJOCO)
  find_package(mujoco QUIET)
  if(NOT mujoco_FOUND)
    message(FATAL_ERROR "MuJoCo not found (Debian: libmujoco-dev); configure with -DMRAC_WITH_MUJOCO=OFF to build without it")
  endif()
  include(cmake/mrac_mujoco_includes.cmake)  # Debian: drop the include folders it lists but lacks
  message(STATUS "mrac: MuJoCo ${mujoco_VERSION} (verify, tests, benchmarks)")
endif()

add_subdirectory(lib)
add_subdirectory(formats)
add_subdirectory(tool)

if(MRAC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRAC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(MRAC_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()

# Install (README "Install"): the mrac tool, the bundled robots and demo clip (share/mrac/: found
# again relative to the executable, formats/mrac/formats/share_dir.hpp), the libraries with their
# public headers, and a CMake package: find_package(mrac) gives mrac::core, mrac::formats, ...
include(CMakePackageConfigHelpers)
set(MRAC_INSTALL_SHARE "${CMAKE_INSTALL_DATADIR}/mrac")
set(MRAC_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/mrac")
install(TARGETS mrac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY models data DESTINATION ${MRAC_INSTALL_SHARE})
# The headers formats/ keeps to itself stay out (hdf5_quiet.hpp needs HDF5's, which the package does not give).
install(DIRECTORY lib/mrac formats/mrac DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp"
        PATTERN "hdf5_quiet.hpp" EXCLUDE PATTERN "mocap_text.hpp" EXCLUDE)
set(_mrac_exported mrac_core mrac_optimise mrac_formats)
if(MRAC_WITH_MUJOCO)
  list(APPEND _mrac_exported mrac_verify)
endif()
install(TARGETS ${_mrac_exported} EXPORT mracTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT mracTargets NAMESPACE mrac:: DESTINATION ${MRAC_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/mracConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/mracConfig.cmake
                              INSTALL_DESTINATION ${MRAC_INSTALL_CMAKEDIR} PATH_VARS MRAC_INSTALL_SHARE)
# 0.x: a minor version may change the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mracConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mracConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/mracConfigVersion.cmake
              cmake/mrac_mujoco_includes.cmake DESTINATION ${MRAC_INSTALL_CMAKEDIR})
