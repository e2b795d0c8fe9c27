#!/usr/bin/env bash
# Configures (once) and builds teamgrasp into build/ with two jobs.
# Incremental: a second run rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# Under CI (CI=true) warnings are errors: the build is kept warning-free.
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEAMGRASP_WERROR=$werror
elif [ "$werror" = ON ]; then
  cmake -S . -B build -DTEAMGRASP_WERROR=ON > /dev/null
fi
cmake --build build -j "${TEAMGRASP_JOBS:-2}"
