#!/usr/bin/env bash
# Configures (once) and builds teamgrasp into build/ with two jobs.
# Incremental: a second run rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j "${TEAMGRASP_JOBS:-2}"
