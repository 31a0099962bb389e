find_package(benchmark REQUIRED)
add_executable(mrac_bench bench_dynamics.cpp)
target_link_libraries(mrac_bench PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_compile_definitions(mrac_bench PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")

add_executable(mrac_bench_filter bench_filter.cpp)
target_link_libraries(mrac_bench_filter PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_include_directories(mrac_bench_filter PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # filter_fixture.hpp
target_compile_definitions(mrac_bench_filter PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# Mocap readers, writer and retargeting (a separate executable: bench_dynamics.cpp is edited elsewhere).
add_executable(mrac_bench_mocap bench_mocap.cpp)
target_link_libraries(mrac_bench_mocap PRIVATE mrac::formats mrac::core benchmark::benchmark mrac::optimise)
target_compile_definitions(mrac_bench_mocap PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                           MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data" MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")
