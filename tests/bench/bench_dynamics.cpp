// Dynamics benchmarks (placeholder body replaced with the robot fixtures and MuJoCo).
#include <benchmark/benchmark.h>
BENCHMARK_MAIN();
