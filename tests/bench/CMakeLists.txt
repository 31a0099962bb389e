find_package(benchmark REQUIRED)
add_executable(mrac_bench bench_dynamics.cpp)
target_link_libraries(mrac_bench PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_compile_definitions(mrac_bench PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")

# CCLIK throughput (IK frames per second per core), its own executable.
add_executable(mrac_bench_ik bench_ik.cpp)
target_link_libraries(mrac_bench_ik PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_include_directories(mrac_bench_ik PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mrac_bench_ik PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")
