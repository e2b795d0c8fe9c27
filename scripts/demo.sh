#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled chair:
# check -> precompute -> plan -> validate.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
run() { echo; echo "== teamgrasp $*"; build/bin/teamgrasp "$@"; }
run check examples/chair/problem.json
run precompute examples/chair/problem.json -o out/chair.tgc
run inspect --verify out/chair.tgc
run plan out/chair.tgc -o out/plan.json --trace out/trace.jsonl
run validate examples/chair/problem.json out/plan.json
