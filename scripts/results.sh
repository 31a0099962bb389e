#!/usr/bin/env bash
# Regenerates docs/figures/ and the tables of docs/results.md: the paper's section VII study on a
# reaching clip of the corpus, each speed replayed in MuJoCo (needs ../shared/corpus and a build).
#   bash scripts/results.sh            # figures into docs/figures, tables on stdout
set -euo pipefail
cd "$(dirname "$0")/.."
MRAC=${MRAC:-build/tool/mrac}
CORPUS=${MRAC_CORPUS:-../shared/corpus}
OUT=${OUT:-results-out}
FIG=docs/figures
BANDAI=$CORPUS/mocap/bandai
[ -d "$BANDAI" ] || { echo "results.sh: $BANDAI not found (set MRAC_CORPUS)" >&2; exit 77; }
mkdir -p "$OUT" "$FIG"

# Figure 5 and the reaching clip's figures 6-11: raise both hands, four speeds.
clip=$BANDAI/dataset-2_raise-up-both-hands_normal_001.bvh
files=()
for s in 1.5 1 0.6667 0.1; do
  "$MRAC" run "$clip" --speed "$s" --verify -o "$OUT/raise_x$s.h5" > /dev/null || true  # exit 5 = infeasible, still written
  files+=("$OUT/raise_x$s.h5")
done
"$MRAC" report "${files[@]}" --overlay "$FIG/fig5_zmp_speeds" > /dev/null || true
"$MRAC" report "$OUT/raise_x1.5.h5" --figures "$OUT/fig" > /dev/null || true
cp "$OUT/fig/raise_x1.5.torso_x.svg" "$FIG/fig6_torso_x.svg"
cp "$OUT/fig/raise_x1.5.snapshots.svg" "$FIG/fig7_snapshots.svg"
cp "$OUT/fig/raise_x1.5.sim_reference_cop_x.svg" "$FIG/fig8_reference_simulated_zmp_x.svg"
cp "$OUT/fig/raise_x1.5.sim_filtered_cop_x.svg" "$FIG/fig9_filtered_simulated_zmp_x.svg"
cp "$OUT/fig/raise_x1.5.foot_zmp_x.svg" "$FIG/fig10_foot_zmp_x.svg"
cp "$OUT/fig/raise_x1.5.foot_forces.svg" "$FIG/fig11_foot_forces.svg"

# The MuJoCo table: every standing clip at its own speed and faster.
for c in demo:data/demo_reach_wave.bvh wave:$BANDAI/dataset-2_wave-right-hand_normal_001.bvh \
         raise:$clip bow:$BANDAI/dataset-1_bow_normal_001.bvh; do
  for s in 1 1.5 2 3; do
    "$MRAC" run "${c#*:}" --speed "$s" --verify -o "$OUT/${c%%:*}_x$s.h5" > /dev/null || true
  done
done
python3 - "$OUT" <<'PY'
import json, sys, os
out = sys.argv[1]
print("| clip | speed | reference ZMP outside the support (shrunk / true) | verdict | filtered replay | corner lift | slip | CoP vs ZMP median / p95 | reference replay | corner lift | slip |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for c in ["demo", "wave", "raise", "bow"]:
    for s in ["1", "1.5", "2", "3"]:
        p = os.path.join(out, "%s_x%s.report.json" % (c, s))
        if not os.path.exists(p):
            continue
        j = json.load(open(p))
        v, r = j["verify"]["filtered"], j["verify"].get("reference")
        lost = " (lost at %.2f s)" % (v["steps"] / j["rate_hz"]) if any("balance lost" in x for x in j["reasons"]) else ""
        cell = lambda x: "%s | %.1f mm | %.2f cm" % (x["verdict"], 1000 * max(x["max_corner_lift_m"]), 100 * max(x["max_slip_m"]))
        print("| %s | %s× | %.2f / %.2f s | %s%s | %s | %.2f / %.2f cm | %s |" % (
            c, s, j["reference"]["time_outside_s"], j["reference"]["time_outside_true_support_s"],
            j["verdict"].replace("_", " "), lost, cell(v), 100 * v["cop_vs_zmp_m"]["median"], 100 * v["cop_vs_zmp_m"]["p95"],
            cell(r) if r else "-"))
PY
