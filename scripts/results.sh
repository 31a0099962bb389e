#!/usr/bin/env bash
# Regenerates docs/figures/ and the tables of docs/results.md: the paper's section VII study on CMU
# 13_26 in upper-body mode (four speeds, both modifications, MuJoCo PD replay and closed loop at 1x),
# and the MuJoCo table of the standing clips (needs ../shared/corpus and a build).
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

# The paper's experiment (section VII): CMU 13_26 ("direct traffic, wave", 25 s) in upper-body mode,
# four speeds, both modifications; figures 5-11 from it (figures 8-9 from the closed loop at 1x).
CMU=$CORPUS/mocap/cmu-bvh
clip=$CMU/13_26.bvh
files=()
for s in 1.5 1 0.6667 0.1; do
  for m in exact paper; do
    "$MRAC" run "$clip" --tasks upper-body --speed "$s" --modification "$m" --preview off --yaw-limit off -o "$OUT/13_26_${m}_x$s.h5" > /dev/null || true  # exit 5 = infeasible, still written
  done
  files+=("$OUT/13_26_exact_x$s.h5")
done
"$MRAC" report "${files[@]}" --overlay "$FIG/fig5_zmp_speeds" > /dev/null || true
for m in exact paper; do
  "$MRAC" verify "$OUT/13_26_${m}_x1.h5" > /dev/null || true                      # PD replay (position-controlled robot)
  "$MRAC" verify "$OUT/13_26_${m}_x1.h5" --mode closed-loop > /dev/null || true   # the paper's closed loop
  "$MRAC" report "$OUT/13_26_${m}_x1.h5" --figures "$OUT/fig_$m" > /dev/null || true
done
f=$OUT/fig_exact/13_26_exact_x1
cp "$f.torso_x.svg" "$FIG/fig6_torso_x.svg"
cp "$f.torso_y.svg" "$FIG/fig6_torso_y.svg"
cp "$f.snapshots.svg" "$FIG/fig7_snapshots.svg"
cp "$f.closed_loop_fig8_x.svg" "$FIG/fig8_closed_loop_zmp_x.svg"
cp "$f.closed_loop_fig8_y.svg" "$FIG/fig8_closed_loop_zmp_y.svg"
cp "$f.closed_loop_fig9_x.svg" "$FIG/fig9_closed_loop_zmp_x.svg"
cp "$f.closed_loop_fig9_y.svg" "$FIG/fig9_closed_loop_zmp_y.svg"
cp "$f.foot_zmp_x.svg" "$FIG/fig10_foot_zmp_x.svg"
cp "$f.foot_forces.svg" "$FIG/fig11_foot_forces.svg"
p=$OUT/fig_paper/13_26_paper_x1
cp "$p.torso_x.svg" "$FIG/fig6_paper_torso_x.svg"
cp "$p.torso_y.svg" "$FIG/fig6_paper_torso_y.svg"
python3 - "$OUT" <<'PY'
import json, sys, os
out = sys.argv[1]
print("| speed | modification | reference outside shrunk / true support | largest excursion | verdict | torso moved | longest synchronisation | PD replay | closed loop |")
print("|---|---|---|---|---|---|---|---|---|")
for s in ["1.5", "1", "0.6667", "0.1"]:
    for m in ["exact", "paper"]:
        p = os.path.join(out, "13_26_%s_x%s.report.json" % (m, s))
        if not os.path.exists(p):
            continue
        j = json.load(open(p))
        lost = " (lost at %.1f s: %s)" % (j["lost"]["at_s"], j["lost"]["reason"]) if j["lost"]["lost"] else ""
        pd = j.get("verify", {}).get("filtered", {}).get("verdict", "-")
        cl = j.get("closed_loop", {}).get("verdict", "-")
        print("| %s× | %s | %.2f / %.2f s | %.1f cm | %s%s | %.1f cm | %.2f s | %s | %s |" % (
            s, m, j["reference"]["time_outside_s"], j["reference"]["time_outside_true_support_s"],
            100 * j["reference"]["max_excursion_m"], j["verdict"].replace("_", " "), lost,
            100 * j["filtered"]["max_torso_shift_m"], j["filtered"]["longest_synchronisation_s"], pd, cl))
PY

# The Bandai standing clips (speed-study figures of the earlier docs): raise both hands at 1.5x.
clip=$BANDAI/dataset-2_raise-up-both-hands_normal_001.bvh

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
