#!/usr/bin/env bash
# Runs every libFuzzer harness (tests/fuzz) of a MRAC_FUZZ build, one after the other, seeded from
# data/, models/ and the corpus (tests/fuzz/make_seeds.py; ../shared/corpus or $MRAC_CORPUS_DIR).
#   bash scripts/fuzz.sh [BUILD_DIR] [libFuzzer flags...]
#   bash scripts/fuzz.sh build-asan -max_total_time=30     # the CI smoke run (scripts/sanitize.sh)
#   bash scripts/fuzz.sh build-asan -runs=1000000          # the long runs of docs/robustness.md
# MRAC_FUZZ_HARNESSES="bvh amc" restricts the harnesses (h5: recipes of HDF5 mutations of a valid
# output, tests/fuzz/fuzz_h5.cpp). Working corpora, logs and crashing inputs go
# to BUILD_DIR/fuzz/<harness>/; a crash makes the script fail (copy the input into
# tests/fuzz/regressions/<harness>/ once fixed).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-asan}"
shift || true
[ $# -gt 0 ] || set -- -max_total_time=30
corpus="${MRAC_CORPUS_DIR:-$(pwd)/../shared/corpus}"
harnesses="${MRAC_FUZZ_HARNESSES:-bvh asf amc c3d npz robot params h5}"
seeds="$build/fuzz/seeds"
rm -rf "$seeds"
python3 tests/fuzz/make_seeds.py "$seeds" . "$corpus"
[ -d "$corpus" ] || echo "mrac fuzz: corpus folder $corpus not found: seeding from data/ and models/ only"
# ASan: no leak checks in libFuzzer's own processes (urdfdom/console_bridge keep static state); UB is fatal.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for h in $harnesses; do
  work="$build/fuzz/$h"
  mkdir -p "$work/corpus" "$work/artifacts"
  [ -d "$seeds/$h" ] && cp -n "$seeds/$h"/* "$work/corpus/" 2>/dev/null || true
  cp -n tests/fuzz/regressions/"$h"/* "$work/corpus/" 2>/dev/null || true
  echo "mrac fuzz: $h $*"
  start=$(date +%s)
  if "$build/tests/fuzz/fuzz_$h" "$work/corpus" -artifact_prefix="$work/artifacts/" -rss_limit_mb=2048 -timeout=10 \
       -max_len=131072 -print_final_stats=1 "$@" > "$work/log.txt" 2>&1; then
    result=ok
  else
    result=FAILED
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log.txt" | grep -o '[0-9]*$' || echo "?")
  echo "mrac fuzz: $h: $result, $runs executions in $(( $(date +%s) - start )) s (log: $work/log.txt)"
  [ "$result" = ok ] || { grep -E 'ERROR|SUMMARY|artifact|==[0-9]+==' "$work/log.txt" | head -20; ls "$work/artifacts"; }
done
exit $status
