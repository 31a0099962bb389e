find_package(GTest REQUIRED)
include(GoogleTest)

# The test programs' choice of Ipopt's linear solver (dense_ma27.cpp), compiled once.
add_library(mrac_test_dense_ma27 OBJECT dense_ma27.cpp)
target_link_libraries(mrac_test_dense_ma27 PRIVATE mrac::optimise)

# One helper for every test executable: links the libraries, passes the model and corpus folders.
function(mrac_add_test name)
  cmake_parse_arguments(T "NO_DENSE_MA27" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  if(NOT T_NO_DENSE_MA27)
    list(APPEND T_SOURCES $<TARGET_OBJECTS:mrac_test_dense_ma27>)  # the program's choice, as the CLI's
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE mrac::formats mrac::core mrac::optimise GTest::gtest GTest::gtest_main mrac::warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")
  if(T_PROPERTIES)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${T_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

mrac_add_test(test_spatial SOURCES test_spatial.cpp)
mrac_add_test(test_dynamics SOURCES test_dynamics.cpp)
mrac_add_test(test_robots SOURCES test_robots.cpp)
mrac_add_test(test_bad_model SOURCES test_bad_model.cpp)
# The catalogue of malformed and hostile inputs (docs/robustness.md); the --params reader is in tool/.
# Hostile output files are built with the HDF5 library (tests/fuzz/h5_mutate.hpp).
find_package(HDF5 REQUIRED COMPONENTS C)
mrac_add_test(test_bad_inputs SOURCES test_bad_inputs.cpp LIBS mrac::tool_settings ${HDF5_C_LIBRARIES})
target_include_directories(test_bad_inputs SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
if(MRAC_WITH_MUJOCO)
  target_link_libraries(test_bad_inputs PRIVATE mujoco::mujoco)  # MuJoCo's log (BadInputs.MujocoLogIsKeptInTheOutputFolder)
endif()
# The allocation-counting tests interpose malloc (malloc_counter.hpp), which AddressSanitizer also
# replaces: they cannot run in the sanitizer build (MRAC_SANITIZE / MRAC_FUZZ), only in the normal one.
set(MRAC_SANITIZER_BUILD OFF)
if(MRAC_SANITIZE OR MRAC_FUZZ)
  set(MRAC_SANITIZER_BUILD ON)
endif()
if(NOT MRAC_SANITIZER_BUILD)
  mrac_add_test(test_no_alloc SOURCES test_no_alloc.cpp)
endif()
mrac_add_test(test_filter SOURCES test_filter.cpp)
mrac_add_test(test_yaw_friction SOURCES test_yaw_friction.cpp)
# Ipopt's linear solver is the program's choice: this one starts without the dense MA27 (MUMPS).
mrac_add_test(test_optimise SOURCES test_optimise.cpp NO_DENSE_MA27)
# Issue 11 item 3: regression tests of the filter's fidelity to the paper.
mrac_add_test(test_filter_fidelity SOURCES test_filter_fidelity.cpp)
# Issue 12 item 1: the actor's contact phases (synthetic walks, the corpus).
mrac_add_test(test_contact_phases SOURCES test_contact_phases.cpp)
# Issue 13: trajectories that start and end at rest; lost clips brought to rest before the loss.
mrac_add_test(test_trajectory_ends SOURCES test_trajectory_ends.cpp)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
mrac_add_test(test_speed_study SOURCES test_speed_study.cpp)
# The streamed record against the whole record in memory (mrac run's outputs: tool/run_settings).
mrac_add_test(test_streaming SOURCES test_streaming.cpp LIBS mrac::tool_settings ${HDF5_C_LIBRARIES}
              nlohmann_json::nlohmann_json)
target_include_directories(test_streaming SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
mrac_add_test(test_outputs SOURCES test_outputs.cpp LIBS ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)
target_include_directories(test_outputs SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
# The robot snapshots, parsed with TinyXML (Debian's libtinyxml-dev, a dependency of liburdfdom-dev).
find_library(MRAC_TINYXML_LIBRARY tinyxml REQUIRED)
mrac_add_test(test_snapshots SOURCES test_snapshots.cpp LIBS ${MRAC_TINYXML_LIBRARY})

# The MuJoCo oracle (docs/performance.md, tests/mujoco_util.hpp).
if(MRAC_WITH_MUJOCO)
  mrac_add_test(test_mujoco SOURCES test_mujoco.cpp LIBS mujoco::mujoco)
  mrac_add_test(test_filter_mujoco SOURCES test_filter_mujoco.cpp LIBS mujoco::mujoco)
  mrac_add_test(test_verify SOURCES test_verify.cpp LIBS mrac::verify)
  mrac_add_test(test_upper_body SOURCES test_upper_body.cpp LIBS mrac::verify)
  target_compile_definitions(test_upper_body PRIVATE MRAC_TEST_WITH_MUJOCO=1)
  mrac_add_test(test_stepping SOURCES test_stepping.cpp LIBS mujoco::mujoco mrac::verify)
  target_compile_definitions(test_stepping PRIVATE MRAC_TEST_WITH_MUJOCO=1)
else()
  mrac_add_test(test_stepping SOURCES test_stepping.cpp)
  target_compile_definitions(test_stepping PRIVATE MRAC_TEST_WITH_MUJOCO=0)
  mrac_add_test(test_upper_body SOURCES test_upper_body.cpp)
  target_compile_definitions(test_upper_body PRIVATE MRAC_TEST_WITH_MUJOCO=0)
endif()

# The built binary end to end.
mrac_add_test(test_cli SOURCES test_cli.cpp LIBS nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
target_include_directories(test_cli SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})  # the NaN/Inf scan of every dataset
target_compile_definitions(test_cli PRIVATE MRAC_BINARY="$<TARGET_FILE:mrac>"
                           MRAC_TEST_WITH_MUJOCO=$<BOOL:${MRAC_WITH_MUJOCO}>)
add_dependencies(test_cli mrac)
# Issue 15: a sharded batch on a real single-node Slurm the test starts (skipped without Slurm or the
# corpus); a hard timeout, the daemons dying with the test (tests/test_slurm.cpp).
mrac_add_test(test_slurm SOURCES test_slurm.cpp LIBS nlohmann_json::nlohmann_json PROPERTIES LABELS slurm TIMEOUT 600)
target_compile_definitions(test_slurm PRIVATE MRAC_BINARY="$<TARGET_FILE:mrac>")
add_dependencies(test_slurm mrac)

# Issue 14 item 4: mrac export (the binary end to end; the npz read by numpy and the ROS 2 YAML by PyYAML,
# skipped without them; the mujoco export loaded into MuJoCo when built with it).
mrac_add_test(test_export SOURCES test_export.cpp LIBS nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
target_include_directories(test_export SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})  # fuzz/h5_mutate.hpp: an output without q
target_compile_definitions(test_export PRIVATE MRAC_BINARY="$<TARGET_FILE:mrac>"
                           MRAC_TEST_WITH_MUJOCO=$<BOOL:${MRAC_WITH_MUJOCO}>)
if(MRAC_WITH_MUJOCO)
  target_link_libraries(test_export PRIVATE mujoco::mujoco)
endif()
add_dependencies(test_export mrac)

# The report page in headless Chromium (skipped when Chromium is absent): test_outputs writes the page.
add_test(NAME report_page_renders_in_chromium
  COMMAND ${CMAKE_COMMAND} -E env MRAC_REPORT_OUT=${CMAKE_CURRENT_BINARY_DIR}/report_page.html
          $<TARGET_FILE:test_outputs> --gtest_filter=Outputs.HtmlReportHasEveryPlot:Outputs.HtmlReportMarksTheStopAndTheLoss)
add_test(NAME report_page_loads_in_chromium
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_report.sh ${CMAKE_CURRENT_BINARY_DIR}/report_page.html
          ${CMAKE_CURRENT_BINARY_DIR}/report_page_stopped.html)
set_tests_properties(report_page_loads_in_chromium PROPERTIES DEPENDS report_page_renders_in_chromium SKIP_RETURN_CODE 77)
mrac_add_test(test_skeleton_motion SOURCES test_skeleton_motion.cpp)
mrac_add_test(test_bvh SOURCES test_bvh.cpp)
mrac_add_test(test_asf_amc SOURCES test_asf_amc.cpp)
mrac_add_test(test_c3d SOURCES test_c3d.cpp)
# AMASS / SMPL-family .npz: the fixture and its numpy FK from tests/tools/smpl_fixture.py; mrac run and batch.
mrac_add_test(test_amass SOURCES test_amass.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_amass PRIVATE MRAC_BINARY="$<TARGET_FILE:mrac>")
add_dependencies(test_amass mrac)
# Not in the sanitizer build: this one executable dies in ASan's own start-up, before main (clang 14's
# runtime with Debian 12's glibc 2.36: "CHECK failed: asan_posix.cpp:124 tsd_key_inited" while it
# installs its interceptors, inside dlsym; deterministic for this binary, independent of its code
# paths, -no-pie and -shared-libsan). The retargeting code still runs under the sanitizers in test_cli
# (mrac run and batch on the demo and the corpus clips); docs/robustness.md.
if(NOT MRAC_SANITIZER_BUILD)
  mrac_add_test(test_retarget SOURCES test_retarget.cpp)
endif()
mrac_add_test(test_corpus_pipeline SOURCES test_corpus_pipeline.cpp)
mrac_add_test(test_ik_parts SOURCES test_ik_parts.cpp)
mrac_add_test(test_ik SOURCES test_ik.cpp)
if(NOT MRAC_SANITIZER_BUILD)  # interposes malloc: see test_no_alloc above
  mrac_add_test(test_ik_no_alloc SOURCES test_ik_no_alloc.cpp)
endif()

# The fuzz harnesses (tests/fuzz) replayed without libFuzzer over every input that once crashed them
# (tests/fuzz/regressions/<harness>/) and over the project's own seeds, in every build.
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/harnesses.cmake)
foreach(h IN LISTS MRAC_FUZZ_HARNESSES)
  add_executable(replay_${h} fuzz/fuzz_${h}.cpp fuzz/replay_main.cpp)
  target_link_libraries(replay_${h} PRIVATE mrac::formats mrac::core mrac::warnings)
  target_compile_definitions(replay_${h} PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  add_test(NAME fuzz_regressions_${h} COMMAND replay_${h} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${h})
endforeach()
target_link_libraries(replay_params PRIVATE mrac::tool_settings)
target_link_libraries(replay_h5 PRIVATE mrac::tool_settings ${HDF5_C_LIBRARIES})
target_include_directories(replay_h5 SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})

# The HDF5 output read by h5py (docs/formats.md), skipped when python3-h5py is absent.
add_test(NAME h5py_reads_the_output_run
  COMMAND $<TARGET_FILE:mrac> run ${PROJECT_SOURCE_DIR}/data/demo_reach_wave.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/h5py_check)
add_test(NAME h5py_reads_the_output
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/check_h5py.py ${CMAKE_CURRENT_BINARY_DIR}/h5py_check/demo_reach_wave.h5)
set_tests_properties(h5py_reads_the_output PROPERTIES DEPENDS h5py_reads_the_output_run SKIP_RETURN_CODE 77)

# Issue 14: `cmake --install` of this build to a temporary prefix (then moved), the installed mrac run
# from outside the source tree, and a consumer project built on find_package(mrac) (tests/install_check.sh).
# Not in the sanitizer builds: their libraries need the sanitizer runtimes, which a consumer does not link.
if(NOT MRAC_SANITIZER_BUILD)
  add_test(NAME Install.PrefixRunAndConsumer
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_check
            ${PROJECT_SOURCE_DIR} ${CMAKE_CXX_COMPILER} "${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties(Install.PrefixRunAndConsumer PROPERTIES LABELS install TIMEOUT 600)
endif()
