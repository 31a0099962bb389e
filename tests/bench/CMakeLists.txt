# Benchmarks (Google Benchmark), off the test path: ours against MuJoCo in the same binary
# (docs/performance.md). MuJoCo is linked here and in tests only, never into lib/ or formats/.
find_package(benchmark REQUIRED)
add_executable(mrac_bench bench_dynamics.cpp)
target_link_libraries(mrac_bench PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise mrac::build_flags)
target_compile_definitions(mrac_bench PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")
if(MRAC_WITH_MUJOCO)
  target_link_libraries(mrac_bench PRIVATE mujoco::mujoco)
  target_include_directories(mrac_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # mujoco_util.hpp
  target_compile_definitions(mrac_bench PRIVATE MRAC_WITH_MUJOCO=1)
else()
  target_compile_definitions(mrac_bench PRIVATE MRAC_WITH_MUJOCO=0)
endif()

add_executable(mrac_bench_filter bench_filter.cpp)
target_link_libraries(mrac_bench_filter PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise mrac::build_flags)
target_include_directories(mrac_bench_filter PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # filter_fixture.hpp
target_compile_definitions(mrac_bench_filter PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# Mocap readers, writer and retargeting (a separate executable: bench_dynamics.cpp is edited elsewhere).
add_executable(mrac_bench_mocap bench_mocap.cpp)
target_link_libraries(mrac_bench_mocap PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise mrac::build_flags)
target_compile_definitions(mrac_bench_mocap PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                           MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")


# CCLIK throughput (IK frames per second per core), its own executable.
add_executable(mrac_bench_ik bench_ik.cpp)
target_link_libraries(mrac_bench_ik PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise mrac::build_flags)
target_include_directories(mrac_bench_ik PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mrac_bench_ik PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")

# Whole pipeline per core (parse, retarget, IK, filter, writing).
add_executable(mrac_bench_pipeline bench_pipeline.cpp)
target_link_libraries(mrac_bench_pipeline PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise mrac::build_flags)
target_compile_definitions(mrac_bench_pipeline PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                           MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")

# The output phase of a long (looped) clip against its pipeline, and the peak RSS each writer adds.
add_executable(mrac_bench_outputs bench_outputs.cpp)
target_link_libraries(mrac_bench_outputs PRIVATE mrac::tool_settings mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_compile_definitions(mrac_bench_outputs PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                           MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
