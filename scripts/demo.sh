#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled chair:
# check -> precompute -> plan -> validate, then the plan's pictures, glTF scene and viewer page,
# and the team's motions: planned, validated and played in a second viewer page.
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
run render examples/chair/problem.json out/plan.json -o out/pictures
run export --gltf examples/chair/problem.json out/plan.json out/plan.glb
run view examples/chair/problem.json out/plan.json -o out/plan.html
run motion examples/chair/problem.json out/plan.json -o out/motions.json
run validate examples/chair/problem.json out/plan.json --motions out/motions.json
run view examples/chair/problem.json out/plan.json --motions out/motions.json -o out/motions.html
echo
echo "The plan's pictures are in out/pictures/ (overview.png: every operation side by side);"
echo "out/plan.glb opens in any glTF viewer; open out/plan.html in a browser for the 3-D viewer,"
echo "and out/motions.html to watch the team carry the plan out (out/motions.json: the motions)."
