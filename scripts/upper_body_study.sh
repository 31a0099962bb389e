#!/usr/bin/env bash
# The upper-body study over every corpus clip and every bundled robot (issue 11's proof; the ctest
# UpperBodyCorpus checks the verdicts and ASIMO's replays, this adds every robot's MuJoCo replays):
# each clip at 1x in upper-body mode with the torso preview as by default, the output and the
# unfiltered reference replayed in MuJoCo (PD, position-controlled robot), and the closed loop
# (torque-controlled robot under MRAC). Prints a markdown table; the outputs stay in $OUT.
#   bash scripts/upper_body_study.sh                    # needs ../shared/corpus and a build
#   ROBOTS="asimo h1" CLOSED_LOOP=no bash scripts/upper_body_study.sh
set -euo pipefail
cd "$(dirname "$0")/.."
MRAC=${MRAC:-build/tool/mrac}
CORPUS=${MRAC_CORPUS:-../shared/corpus}
OUT=${OUT:-upper-body-study}
ROBOTS=${ROBOTS:-asimo h1 talos g1 g1_23dof}
CLOSED_LOOP=${CLOSED_LOOP:-yes}
M=$CORPUS/mocap
[ -d "$M" ] || { echo "upper_body_study.sh: $M not found (set MRAC_CORPUS)" >&2; exit 77; }
CLIPS=(
  "bow:$M/bandai/dataset-1_bow_normal_001.bvh"
  "punch:$M/bandai/dataset-1_punch_normal_001.bvh"
  "raise:$M/bandai/dataset-2_raise-up-both-hands_normal_001.bvh"
  "wave:$M/bandai/dataset-2_wave-right-hand_normal_001.bvh"
  "02_01:$M/cmu-bvh/02_01.bvh"
  "02_04:$M/cmu-bvh/02_04.bvh"
  "13_10:$M/cmu-bvh/13_10.bvh"
  "13_26:$M/cmu-bvh/13_26.bvh"
  "14_07:$M/cmu-bvh/14_07.bvh"
  "07_05:$M/cmu-asfamc/07_05-walk.amc"
  "131_04:$M/cmu-asfamc/131_04-dance.amc"
)
mkdir -p "$OUT"
for robot in $ROBOTS; do
  for c in "${CLIPS[@]}"; do
    name=${c%%:*}
    out="$OUT/${robot}_${name}.h5"
    "$MRAC" run "${c#*:}" --robot "$robot" --tasks upper-body --verify -o "$out" > /dev/null 2>&1 || true
    if [ "$CLOSED_LOOP" = yes ] && [ -f "$out" ]; then
      "$MRAC" verify "$out" --mode closed-loop > /dev/null 2>&1 || true
    fi
  done
done
python3 - "$OUT" "$ROBOTS" <<'PY'
import json, os, sys
out, robots = sys.argv[1], sys.argv[2].split()
names = ["bow", "punch", "raise", "wave", "02_01", "02_04", "13_10", "13_26", "14_07", "07_05", "131_04"]
print("| robot | clip | verdict | preview | PD replay of the output | of the reference | closed loop |")
print("|---|---|---|---|---|---|---|")
count = {}
for r in robots:
    for n in names:
        p = os.path.join(out, "%s_%s.report.json" % (r, n))
        if not os.path.exists(p):
            print("| %s | %s | (no report) | | | | |" % (r, n))
            continue
        j = json.load(open(p))
        v = j.get("verify", {})
        pd = v.get("filtered", {}).get("verdict", "-")
        ref = v.get("reference", {}).get("verdict", "-")
        cl = j.get("closed_loop", {}).get("verdict", "-")
        pv = j.get("preview", {})
        pre = "%.1f cm" % (100 * pv["max_torso_offset_m"]) if pv.get("used") else "-"
        verdict = j["verdict"].replace("_", " ")
        if j["verdict"] == "infeasible":
            verdict += ": " + j["reasons"][0][:70]
        print("| %s | %s | %s | %s | %s | %s | %s |" % (r, n, verdict, pre, pd, ref, cl))
        count.setdefault(r, {}).setdefault(pd, 0)
        count[r][pd] += 1
print()
for r in robots:
    print("%s: PD replay of the output %s" % (r, ", ".join("%s %d" % kv for kv in sorted(count.get(r, {}).items()))))
PY
