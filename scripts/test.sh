#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite through ctest,
# then prints how many tests were skipped (a test skips when what it needs is
# missing: minizinc, chromium, root for tmpfs mounts; scripts/install-deps.sh
# --bench --mpi installs the packages).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
set +e
ctest --test-dir build --output-on-failure -j 2 "$@" 2>&1 | tee build/ctest.log
rc=${PIPESTATUS[0]}
set -e
# ctest lists them after its summary: "<tab>N - Suite.Name (Skipped)".
skipped=$(grep -cE '^\s+[0-9]+ - .* \(Skipped\)$' build/ctest.log || true)
echo "tests skipped: $skipped"
grep -E '^\s+[0-9]+ - .* \(Skipped\)$' build/ctest.log || true
exit "$rc"
