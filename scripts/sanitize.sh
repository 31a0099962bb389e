#!/usr/bin/env bash
# The sanitizer job (CI, after scripts/test.sh): builds everything with AddressSanitizer and
# UndefinedBehaviorSanitizer plus the libFuzzer harnesses in build-asan/ (MRAC_FUZZ=ON), runs the unit
# tests there, then a short fuzz run of each harness (MRAC_FUZZ_SECONDS, default 30). docs/robustness.md.
# Warnings are errors here (MRAC_WERROR: clang-14, tests and harnesses included), as in scripts/gcc.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh --test
start=$(date +%s)
if [ ! -f build-asan/CMakeCache.txt ]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
        -DMRAC_FUZZ=ON -DMRAC_BUILD_BENCH=OFF -DMRAC_WERROR=ON "$@"
fi
cmake --build build-asan -j "${MRAC_JOBS:-$(nproc)}"
echo "mrac sanitize: built in $(( $(date +%s) - start )) s"
# Not under the sanitizers (they run in the normal job): the MuJoCo oracle and replay suites (third-party code)
# and the corpus studies (~12 s in the normal build, ~35x that instrumented: beyond this job's
# time budget; Stepping.CorpusWalks* took 526 s of this job's 1,446 s on 2026-12-25), and the sharded batch on a real Slurm (Slurm.*: the same mrac code runs instrumented in
# Cli.BatchShards*, Cli.Shards*, Cli.BatchSlurm*). The allocation-counting tests and test_retarget are not even built here
# (tests/CMakeLists.txt says why).
exclude='^(MuJoCoOracle|MjcfWriter|FilterMujoco|Verify|SpeedStudy|CorpusPipeline|UpperBodyCorpus|Slurm)\.|^Stepping\.Corpus|report_page|h5py'
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:strict_string_checks=1:check_initialization_order=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
(cd build-asan && ctest --output-on-failure -j "$(nproc)" --timeout 1500 -E "$exclude")
echo "mrac sanitize: unit tests done at $(( $(date +%s) - start )) s"
bash scripts/fuzz.sh build-asan -max_total_time="${MRAC_FUZZ_SECONDS:-30}"
echo "mrac sanitize: done in $(( $(date +%s) - start )) s"
