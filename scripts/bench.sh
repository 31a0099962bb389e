#!/usr/bin/env bash
# Runs every benchmark (tests/bench/, Google Benchmark) and prints each figure also in
# RNEA-equivalents: its CPU time divided by the CPU time of our RNEA on the same robot in the same run
# (the bundled ASIMO-class robot where a benchmark names none), with MuJoCo's RNEA in the same unit
# beside it. Absolute times on shared VMs vary 3-4x from day to day; these ratios do not
# (docs/performance.md keeps them as the headline figures).
#
#   scripts/bench.sh [build-dir]        (default build/; builds the benchmark targets with -j1)
#   REPS=3 MIN_TIME=0.2 JOBS=1 scripts/bench.sh
# Output: one table on stdout; the raw JSON of every binary in $OUT (default a temporary folder, kept).
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
REPS=${REPS:-3}
MIN_TIME=${MIN_TIME:-0.2}
OUT=${OUT:-$(mktemp -d -t mrac_bench.XXXXXX)}
mkdir -p "$OUT"
BINS=(mrac_bench mrac_bench_filter mrac_bench_ik mrac_bench_mocap mrac_bench_pipeline)
if [ ! -f "$B/CMakeCache.txt" ]; then
  echo "bench.sh: no CMake build in '$B' (configure first: scripts/build.sh or docs/performance.md)" >&2
  exit 2
fi
cmake --build "$B" -j "${JOBS:-1}" --target "${BINS[@]}" >/dev/null
for b in "${BINS[@]}"; do
  echo "bench.sh: $b ..." >&2
  # The dynamics binary runs first and last: RNEA is the unit, measured around the others.
  "$B/tests/bench/$b" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
    --benchmark_min_time="$MIN_TIME" --benchmark_out="$OUT/$b.json" --benchmark_out_format=json >/dev/null
done
"$B/tests/bench/mrac_bench" --benchmark_filter='^RNEA/' --benchmark_repetitions="$REPS" \
  --benchmark_report_aggregates_only=true --benchmark_min_time="$MIN_TIME" \
  --benchmark_out="$OUT/mrac_bench.rnea_after.json" --benchmark_out_format=json >/dev/null
echo "bench.sh: raw results in $OUT" >&2
python3 - "$OUT" "${BINS[@]}" <<'PY'
import json, os, sys
out, bins = sys.argv[1], sys.argv[2:]
scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
def load(path):
    with open(path) as f:
        d = json.load(f)
    return d.get("context", {}), [r for r in d["benchmarks"] if r.get("aggregate_name", "median") == "median"
                                  and not r.get("error_occurred")]
ctx, _ = load(os.path.join(out, "mrac_bench.json"))
rows = {}
for b in bins:
    rows[b] = load(os.path.join(out, b + ".json"))[1]
after = load(os.path.join(out, "mrac_bench.rnea_after.json"))[1]
def base(name):
    return name.split("_median")[0]
def seconds(r):
    return r["cpu_time"] * scale[r["time_unit"]]
rnea, mj = {}, {}
for r in rows["mrac_bench"] + after:  # the lower of the two RNEA runs: the unit, on the day's machine
    parts = base(r["name"]).split("/")
    if parts[0] == "RNEA" and len(parts) == 3:
        d = rnea if parts[2] == "ours" else mj
        d[parts[1]] = min(d.get(parts[1], float("inf")), seconds(r))
robots = sorted(rnea)
print("# mrac benchmarks in RNEA-equivalents (CPU time / our RNEA on the same robot, same run)")
print("# machine: %s, %d CPUs at %s MHz, load %s; date %s" % (
    ctx.get("host_name", "?"), ctx.get("num_cpus", 0), ctx.get("mhz_per_cpu", "?"),
    "/".join("%.1f" % x for x in ctx.get("load_avg", [])) or "?", ctx.get("date", "?")))
print("# RNEA, the unit: " + ", ".join("%s %.2f us (MuJoCo %.2f us = %.2f RNEA-eq)" % (
    k, rnea[k] * 1e6, mj.get(k, float("nan")) * 1e6, mj.get(k, float("nan")) / rnea[k]) for k in robots))
print("%-58s %18s %8s %12s" % ("benchmark", "CPU time", "RNEA-eq", "MuJoCo RNEA"))
# Per item where a benchmark counts items (filter steps, IK steps, output control steps of the whole
# pipeline, mocap frames), else per iteration.
rates = [("items_per_second", "item"), ("output_steps_per_s", "step"), ("mocap_frames_per_s", "frame"),
         ("frames/s", "frame")]
for b in bins:
    for r in rows[b]:
        name = base(r["name"])
        parts = name.replace("BM_", "").split("/")
        robot = next((k for k in robots if any(p == k or p.startswith(k + "_") for p in parts)), "asimo")
        per = "iter"
        t = seconds(r)
        for key, what in rates:
            if key in r and r[key] > 0:
                t, per = 1.0 / r[key], what
                break
        unit = rnea.get(robot)
        eq = t / unit if unit else float("nan")
        label = name if b == "mrac_bench" else b.replace("mrac_bench_", "") + ": " + name
        print("%-58s %9.3g us/%-5s %8.3g %12.2f" % (label, t * 1e6, per, eq,
              mj.get(robot, float("nan")) / unit if unit else float("nan")))
PY
