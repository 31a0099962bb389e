#!/usr/bin/env bash
# Loads an mrac HTML report in headless Chromium: the page must load with no console errors and
# show its plots (SVG elements with drawn lines). Exit 77 (skip) when Chromium is absent.
set -euo pipefail
page="$1"
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then echo "chromium not installed: skipping the browser test"; exit 77; fi
[ -s "$page" ] || { echo "report page $page missing"; exit 1; }
profile=$(mktemp -d)
log=$(mktemp)
trap 'rm -rf "$profile" "$log"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --user-data-dir="$profile" --enable-logging=stderr --v=0)
dom=$(timeout 120 "$chromium" "${flags[@]}" --dump-dom "file://$(realpath "$page")" 2>"$log")
if grep -E "CONSOLE|Uncaught|ERR_FILE_NOT_FOUND" "$log" | grep -v "dbus" ; then
  echo "console errors while loading the report"; exit 1
fi
plots=$(grep -o '<svg class="plot"' <<<"$dom" | wc -l)
lines=$(grep -o '<polyline' <<<"$dom" | wc -l)
verdict=$(grep -o 'id="verdict">[a-z_]*<' <<<"$dom" | head -1)
echo "plots $plots, lines $lines, $verdict"
[ "$plots" -ge 9 ] || { echo "expected at least 9 plots"; exit 1; }
[ "$lines" -ge 15 ] || { echo "expected at least 15 plotted series"; exit 1; }
[ -n "$verdict" ] || { echo "no verdict on the page"; exit 1; }
snapshots=$(grep -o '<g class="snapshot"' <<<"$dom" | wc -l)
echo "robot snapshots: $snapshots figures"
[ "$snapshots" -ge 2 ] || { echo "expected the robot snapshots (fig. 7) on the page"; exit 1; }
echo "report renders in Chromium"
