#!/usr/bin/env bash
# Two builds of mrac on the same corpus runs, their outputs compared: every HDF5 dataset's bytes and
# attribute, the report JSON less its timings and version, robot.csv byte for byte (issue 18: each
# streaming step is claimed to leave the outputs bit-identical; docs/performance.md).
# Usage: scripts/compare_builds.sh OLD_MRAC NEW_MRAC   (needs ../shared/corpus and python3-h5py)
# Prints one line per run: SAME or DIFF and what differs. Exit 1 when any run differs.
set -euo pipefail
cd "$(dirname "$0")/.."
old=${1:?usage: compare_builds.sh OLD_MRAC NEW_MRAC}
new=${2:?usage: compare_builds.sh OLD_MRAC NEW_MRAC}
C=${MRAC_CORPUS:-../shared/corpus}/mocap
[ -d "$C" ] || { echo "compare_builds.sh: no corpus at $C (set MRAC_CORPUS)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bad=0
i=0
while IFS='|' read -r clip robot flags; do
  i=$((i + 1))
  for v in old new; do
    bin=$old; [ $v = new ] && bin=$new
    # shellcheck disable=SC2086
    "$bin" run "$C/$clip" --robot "$robot" $flags -o "$tmp/$v-$i" --progress no >"$tmp/$v-$i.log" 2>&1 || true
  done
  h=$(ls "$tmp/new-$i"/*.h5 2>/dev/null | head -1 || true)
  if [ -z "$h" ]; then echo "$i $clip $robot $flags: no output ($(tail -1 "$tmp/new-$i.log"))"; bad=1; continue; fi
  b=$(basename "$h" .h5)
  r=$(/usr/bin/python3 scripts/compare_outputs.py "$tmp/old-$i/$b.h5" "$h" | tr '\n' ' ')
  cmp -s "$tmp/old-$i/$b.robot.csv" "$tmp/new-$i/$b.robot.csv" && csv=same || csv=DIFF
  # The page: its mrac version line aside (informative: a build may draw a long output differently).
  cmp -s <(grep -v 'mrac [0-9]' "$tmp/old-$i/$b.html") <(grep -v 'mrac [0-9]' "$tmp/new-$i/$b.html") && page=same ||
    page=differs
  echo "$i $clip $robot $flags: $r csv $csv page $page"
  case "$r $csv" in SAME*" csv same"|SAME*same) ;; *) bad=1 ;; esac
done <<'RUNS'
cmu-bvh/13_26.bvh|h1|--tasks upper-body
cmu-asfamc/131_04-dance.amc|g1|--tasks upper-body
bandai/dataset-1_bow_normal_001.bvh|talos|
cmu-bvh/02_01.bvh|asimo|--tasks whole-body
cmu-c3d/cmu_dribble_shoot_basketball.c3d|g1_23dof|
bandai/dataset-2_wave-right-hand_normal_001.bvh|asimo|--speed 2
cmu-bvh/13_26.bvh|asimo|--speed 1.5 --tasks whole-body
cmu-asfamc/07_05-walk.amc|h1|--tasks stepping
bandai/dataset-1_punch_normal_001.bvh|h1|--landmark-smoothing 0
cmu-bvh/13_26.bvh|g1|--tasks upper-body --csv-effort --csv-base
RUNS
exit $bad
