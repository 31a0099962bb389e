#!/usr/bin/env bash
# The output phase of long clips (issues 16 and 18; docs/performance.md "Output phase"):
#  1. the peak RSS and wall time of `mrac run` on the demo clip played forwards and backwards until it
#     lasts 1 and 10 minutes (GNU time's maximum resident set size of the child process), with
#     --json-trajectory no (the default) and, for 1 minute, yes;
#  2. build/tests/bench/mrac_bench_outputs: each writer's time as a share of the pipeline's time for
#     the same clip in the same process, and the peak RSS it adds.
# Usage: scripts/output_bench.sh [BUILD_DIR]   (default build; needs targets mrac and mrac_bench_outputs)
# MINUTES="1 10" by default; SKIP_BENCH=1 skips part 2.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
mrac=$build/tool/mrac
[ -x "$mrac" ] || { echo "output_bench.sh: $mrac not built (cmake --build $build -j1 --target mrac)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A BVH of the demo clip looped (ping-pong: continuous at the seams) to `minutes` of motion.
looped() {
  python3 - "$1" "$2" <<'PY'
import sys
minutes, out = float(sys.argv[1]), sys.argv[2]
lines = open("data/demo_reach_wave.bvh").read().splitlines()
m = next(i for i, l in enumerate(lines) if l.strip() == "MOTION")
frames = [l for l in lines[m + 3:] if l.strip()]
rate = 1.0 / float(lines[m + 2].split(":")[1])
want = int(minutes * 60 * rate) + 1
period = 2 * (len(frames) - 1)
with open(out, "w") as f:
    f.write("\n".join(lines[:m + 1]) + "\n")
    f.write("Frames: %d\n%s\n" % (want, lines[m + 2]))
    for i in range(want):
        k = i % period
        f.write(frames[k if k < len(frames) else period - k] + "\n")
PY
}

printf '%-8s %-16s %12s %10s %s\n' clip trajectory_json peak_rss_MB wall_s "pipeline (from mrac run)"
for min in ${MINUTES:-1 10}; do
  clip=$tmp/looped_${min}min.bvh
  looped "$min" "$clip"
  for tj in no yes; do
    [ "$tj" = yes ] && [ "$min" != 1 ] && continue
    out=$tmp/out_${min}_$tj
    /usr/bin/time -f '%M %e' -o "$tmp/time" "$mrac" run "$clip" -o "$out" --json-trajectory "$tj" >"$tmp/log" 2>&1 || {
      rc=$?; [ $rc -eq 5 ] || { cat "$tmp/log"; exit $rc; }; }
    read -r kb wall <"$tmp/time"
    printf '%-8s %-16s %12.1f %10s %s\n' "${min}min" "$tj" "$(echo "$kb / 1024" | bc -l)" "$wall" \
      "$(grep -o 'retarget.*' "$tmp/log" | head -1)"
    rm -rf "$out"
  done
done

if [ "${SKIP_BENCH:-0}" != 1 ]; then
  bench=$build/tests/bench/mrac_bench_outputs
  [ -x "$bench" ] || { echo "output_bench.sh: $bench not built" >&2; exit 2; }
  MRAC_BENCH_OUTPUT_SECONDS=${BENCH_SECONDS:-60} "$bench" --benchmark_min_time=0.01
fi
