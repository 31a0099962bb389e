#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/tool/mrac inspect models/asimo
