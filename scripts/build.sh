#!/usr/bin/env bash
# Configures (when build/ is new) and builds mrac in build/ (Release, clang-14: see docs/performance.md
# for why): everything, or only the targets named by --target (scripts/demo.sh: the mrac tool alone,
# not the tests and benchmarks). Other arguments go to the first configure.
set -euo pipefail
cd "$(dirname "$0")/.."
targets=() configure=()
while [ $# -gt 0 ]; do
  case "$1" in
    --target) targets+=(--target "$2"); shift 2 ;;
    *) configure+=("$1"); shift ;;
  esac
done
bash scripts/deps.sh
if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 "${configure[@]}"
fi
cmake --build build -j "$(nproc)" "${targets[@]}"
