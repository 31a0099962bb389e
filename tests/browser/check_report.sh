#!/usr/bin/env bash
# Loads mrac HTML reports in headless Chromium: each page must load with no console errors and nothing
# fetched (no src/href to a network address, no fetch API in the page, and the page's
# Content-Security-Policy default-src 'none', so that a fetch would be refused and logged as a console
# error), with one script only, the robot viewer's inline one (and its JSON data), and show its plots (SVG elements with drawn lines), the verdict in words,
# the support bounds on the ZMP-over-time plots, the lead-in and the time marks on every time plot and
# the joint limit use bars. Usage: check_report.sh PAGE [STOPPED_PAGE]: the second page is of a clip
# stopped before a loss of balance (tests/test_outputs.cpp writes both). The robot viewer of the first
# page: drawn by its script (data-drawn), at #t= a time the frame nearest it, and two times give two
# different pictures (screenshots of the figure alone, #t=T&labels=0) while the same time twice gives
# the same. Exit 77 (skip) when Chromium is absent.
set -euo pipefail
page="$1"
stopped_page="${2:-}"
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then echo "chromium not installed: skipping the browser test"; exit 77; fi
profile=$(mktemp -d)
log=$(mktemp)
shots=$(mktemp -d)
trap 'rm -rf "$profile" "$log" "$shots"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --user-data-dir="$profile" --enable-logging=stderr --v=0)
count() { grep -o -- "$1" <<<"$dom" | wc -l; }
fail() { echo "$1: $2"; exit 1; }

# Loads $1 into $dom, with the common checks.
load() {
  local p="$1"
  [ -s "$p" ] || fail "$p" "report page missing"
  dom=$(timeout 120 "$chromium" "${flags[@]}" --dump-dom "file://$(realpath "$p")" 2>"$log")
  if grep -E "CONSOLE|Uncaught|ERR_FILE_NOT_FOUND" "$log" | grep -v "dbus" ; then
    fail "$p" "console errors while loading the report"
  fi
  # Scripts: the viewer's data (not run) and its one inline script, none with a source.
  [ "$(count '<script')" -eq 2 ] || fail "$p" "expected the viewer's two script elements, found $(count '<script')"
  [ "$(count '<script id="viewer_data" type="application/json">')" -eq 1 ] || fail "$p" "no viewer data"
  [ "$(count '<script>')" -eq 1 ] || fail "$p" "the viewer's inline script is missing or a script has attributes"
  [ -z "$(grep -oE '(src|href)="(https?:)?//' <<<"$dom" || true)" ] || fail "$p" "the page fetches something"
  [ -z "$(grep -oE '<[a-z]+ [^>]*src=' <<<"$dom" || true)" ] || fail "$p" "an element with a source"
  for api in 'fetch(' 'XMLHttpRequest' 'WebSocket' 'EventSource' 'sendBeacon' 'import(' 'new Image' 'Worker('; do
    [ "$(count "$api")" -eq 0 ] || fail "$p" "the page uses $api"
  done
  [ "$(count "http-equiv=\"Content-Security-Policy\" content=\"default-src 'none';")" -eq 1 ] ||
    fail "$p" "no Content-Security-Policy forbidding fetches"
  grep -qE '<canvas id="viewer_canvas"[^>]*data-drawn="true"' <<<"$dom" ||
    fail "$p" "the robot viewer was not drawn (its script did not run)"
  plots=$(count '<svg class="plot"')
  lines=$(count '<polyline')
  verdict=$(grep -oE 'id="verdict" data-verdict="[a-z_]+">[A-Z][a-z ]+<' <<<"$dom" | head -1)
  echo "$p: plots $plots, lines $lines, $verdict"
  [ "$plots" -ge 12 ] || fail "$p" "expected at least 12 plots"
  [ "$lines" -ge 15 ] || fail "$p" "expected at least 15 plotted series"
  [ -n "$verdict" ] || fail "$p" "no verdict in words on the page"
  [ "$(count '<g class="snapshot"')" -ge 2 ] || fail "$p" "expected the robot snapshots (fig. 7) on the page"
  # ZMP x(t), y(t): the support filled, the shrunk support's two bounds.
  [ "$(count '<polygon class="band support"')" -ge 2 ] || fail "$p" "no support band on the ZMP-over-time plots"
  [ "$(count '<polyline class="band shrunk"')" -ge 4 ] || fail "$p" "no shrunk support bounds on the ZMP-over-time plots"
  # Every time plot (ZMP x, y, torso x, y, δ shift, δ rotation, foot ZMP x, y, forces) shades the lead-in.
  [ "$(count '<rect class="shade lead-in"')" -ge 9 ] || fail "$p" "the lead-in is not shaded on every time plot"
  [ "$(count 'torso modification δ')" -ge 2 ] || fail "$p" "no torso modification δ plots"
  # Position, velocity and torque use per joint, with the 100 % line.
  for k in pos vel tor; do
    [ "$(count "<rect class=\"bar $k")" -ge 10 ] || fail "$p" "no $k use bars"
  done
  [ "$(count '<line class="limit"')" -eq 1 ] || fail "$p" "no 100 % line on the joint limit use"
  [ "$(count 'data-rests-at-limit="true"')" -ge 1 ] || fail "$p" "ASIMO's fingers rest at a limit: not marked"
}

load "$page"
[ "$(count '<line class="mark end"')" -ge 9 ] || fail "$page" "the clip's end is not marked on every time plot"

# The viewer at two times: the frame nearest each (#t=), two different pictures, the same time twice the same.
url="file://$(realpath "$page")"
times=$(grep -oE '"time":\[[-0-9.,]+\]' <<<"$dom" | head -1 | tr -d '"time:[]' | tr ',' '\n')
n=$(wc -l <<<"$times")
[ "$n" -ge 10 ] || fail "$page" "the viewer has $n frames"
t1=$(sed -n "$((n / 4))p" <<<"$times"); t2=$(sed -n "$((3 * n / 4))p" <<<"$times")
for f in $((n / 4 - 1)) $((3 * n / 4 - 1)); do
  t=$(sed -n "$((f + 1))p" <<<"$times")
  d=$(timeout 120 "$chromium" "${flags[@]}" --dump-dom "$url#t=$t" 2>"$log")
  if grep -E "CONSOLE|Uncaught" "$log" | grep -v dbus; then fail "$page#t=$t" "console errors"; fi
  drawn=$(grep -oE '<canvas id="viewer_canvas"[^>]*>' <<<"$d")
  grep -q "data-frame=\"$f\"" <<<"$drawn" || fail "$page#t=$t" "the viewer does not show frame $f (t=$t): $drawn"
done
shot() {
  timeout 120 "$chromium" "${flags[@]}" --hide-scrollbars --window-size=1000,640 --screenshot="$2" "$url#t=$1&labels=0" 2>"$log" >/dev/null
  if grep -E "CONSOLE|Uncaught" "$log" | grep -v dbus; then fail "$page#t=$1" "console errors"; fi
  [ -s "$2" ] || fail "$page#t=$1" "no screenshot"
}
shot "$t1" "$shots/a.png"; shot "$t2" "$shots/b.png"; shot "$t1" "$shots/a2.png"
cmp -s "$shots/a.png" "$shots/a2.png" || fail "$page" "the same time gave two pictures (not deterministic: the comparison below would mean nothing)"
cmp -s "$shots/a.png" "$shots/b.png" && fail "$page" "t=$t1 and t=$t2 give the same picture"
echo "$page: viewer frames $n, t=$t1 and t=$t2 drawn, their pictures differ ($(stat -c %s "$shots/a.png") and $(stat -c %s "$shots/b.png") bytes)"
[ "$(count 'Stopped before the loss')" -eq 0 ] || fail "$page" "a complete clip shown as stopped"

if [ -n "$stopped_page" ]; then
  load "$stopped_page"
  grep -q 'id="verdict" data-verdict="infeasible">Infeasible<' <<<"$dom" || fail "$stopped_page" "not infeasible"
  grep -q 'id="stopped" data-stopped="true">Stopped before the loss<' <<<"$dom" || fail "$stopped_page" "no stopped badge"
  [ "$(count '>balance lost</text>')" -ge 9 ] || fail "$stopped_page" "the loss is not marked on every time plot"
  [ "$(count '<line class="mark usable"')" -ge 9 ] || fail "$stopped_page" "usable_until is not marked on every time plot"
  [ "$(count 'is the stop (the clip cut there')" -ge 1 ] || fail "$stopped_page" "no caption saying the output past usable_until is the stop"
fi
echo "report renders in Chromium"
