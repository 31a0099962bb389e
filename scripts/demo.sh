#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled defaults: the demo clip
# (data/demo_reach_wave.bvh) on the bundled ASIMO-class robot, outputs in mrac-out/. Builds the mrac
# tool only (scripts/test.sh builds the tests and benchmarks).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --target mrac
./build/tool/mrac run data/demo_reach_wave.bvh --robot models/asimo -o mrac-out
echo "open mrac-out/demo_reach_wave.html for the report"
