#!/usr/bin/env bash
# CI: the libraries and the tool built with g++ (Debian 12's GCC 12) beside the clang-14 build, with
# the project's warnings as errors (MRAC_WERROR): code that only one compiler accepts, or that warns,
# does not land. Tests are not rebuilt here (the clang jobs run them). Build folder: build-gcc/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
start=$(date +%s)
if [ ! -f build-gcc/CMakeCache.txt ]; then
  cmake -S . -B build-gcc -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ -DMRAC_WERROR=ON \
        -DMRAC_BUILD_TESTS=OFF -DMRAC_BUILD_BENCH=OFF "$@"
fi
cmake --build build-gcc -j "${MRAC_JOBS:-$(nproc)}"
echo "mrac gcc: built with $(g++ -dumpfullversion) and -Werror in $(( $(date +%s) - start )) s"
