#!/usr/bin/env bash
# Configures and builds mrac in build/ (Release, clang-14: see docs/performance.md for why).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 "$@"
fi
cmake --build build -j "$(nproc)"
