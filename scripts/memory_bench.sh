#!/usr/bin/env bash
# Peak memory of `mrac run` against clip length (issue 18; docs/performance.md "Memory per control
# step"): the demo clip played forwards and backwards (continuous at the seams) until it lasts each of
# MINUTES, run with the default settings; GNU time's maximum resident set size of the process, the
# wall time, the control steps (from mrac's own summary line), and a least-squares line through
# (steps, peak): the bytes per control step and the fixed part.
# Usage: scripts/memory_bench.sh [BUILD_DIR]   (default build; needs the target mrac; MRAC=PATH: another binary)
# MINUTES="1 10" by default (MINUTES="1 10 60": an hour at 200 Hz peaked at 78 MB in about a minute, 2026-12-25).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
mrac=${MRAC:-$build/tool/mrac}
[ -x "$mrac" ] || { echo "memory_bench.sh: $mrac not built (cmake --build $build -j1 --target mrac)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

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

printf '%-8s %10s %12s %10s\n' clip steps peak_rss_MB wall_s
: >"$tmp/points"
for min in ${MINUTES:-1 10}; do
  clip=$tmp/looped_${min}min.bvh
  looped "$min" "$clip"
  out=$tmp/out_$min
  /usr/bin/time -f '%M %e' -o "$tmp/time" "$mrac" run "$clip" -o "$out" --progress no >"$tmp/log" 2>&1 || {
    rc=$?; [ $rc -eq 5 ] || { cat "$tmp/log"; exit $rc; }; }
  read -r kb wall <"$tmp/time"
  steps=$(grep -o '[0-9]* steps at' "$tmp/log" | head -1 | cut -d' ' -f1)
  printf '%-8s %10s %12.1f %10s\n' "${min}min" "$steps" "$(echo "$kb / 1024" | bc -l)" "$wall"
  echo "$steps $kb" >>"$tmp/points"
  rm -rf "$out" "$clip"
done
python3 - "$tmp/points" <<'PY'
import sys
pts = [tuple(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
if len(pts) >= 2:
    n = len(pts); sx = sum(p[0] for p in pts); sy = sum(p[1] * 1024 for p in pts)
    sxx = sum(p[0] ** 2 for p in pts); sxy = sum(p[0] * p[1] * 1024 for p in pts)
    b = (n * sxy - sx * sy) / (n * sxx - sx * sx); a = (sy - b * sx) / n
    print("fit: peak = %.1f MB + %.0f B per control step (least squares over %d clips); "
          "an hour at 200 Hz (720,000 steps): %.0f MB" % (a / 2**20, b, n, (a + b * 720000) / 2**20))
PY
