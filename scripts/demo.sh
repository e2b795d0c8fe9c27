#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled chair.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
echo "== teamgrasp check examples/chair/problem.json"
build/bin/teamgrasp check examples/chair/problem.json
