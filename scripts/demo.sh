#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled chair.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
echo "== teamgrasp check examples/chair/problem.json"
build/bin/teamgrasp check examples/chair/problem.json
echo
echo "== teamgrasp precompute examples/chair/problem.json -o out/chair.tgc"
build/bin/teamgrasp precompute examples/chair/problem.json -o out/chair.tgc
echo
echo "== teamgrasp inspect --verify out/chair.tgc"
build/bin/teamgrasp inspect --verify out/chair.tgc
