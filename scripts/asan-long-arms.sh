#!/usr/bin/env bash
# Arms longer than 8 joints under AddressSanitizer and UBSan: builds the
# `teamgrasp` command (its front and teamgrasp-offline) with clang-14 and -fsanitize=address,undefined in
# build-asan/ (only those targets: -O2, no debug info), then runs the tests of
# tests/examples/test_long_arms.cpp (9- and 12-joint arms through check, the
# coarse precompute, the exact plan and validate; 16 and 17 joints through
# check) against it: the test binary of the normal build calls the sanitized
# command through TEAMGRASP_TEST_CLI. Any sanitizer report fails the run.
#   scripts/asan-long-arms.sh [BUILD]    (BUILD: the normal build folder, default build)
# CI runs it after the test suite (.ci/run).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
normal="${1:-$root/build}"
bd="$root/build-asan"
cxx="${CXX_ASAN:-clang++-14}"
command -v "$cxx" >/dev/null || { echo "asan: $cxx not found (apt-get install clang-14)" >&2; exit 2; }
[ -x "$normal/bin/test_long_arms" ] || { echo "asan: $normal/bin/test_long_arms not built (run scripts/test.sh first)" >&2; exit 2; }
san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-sanitize=vptr -fno-omit-frame-pointer"
echo "asan: building teamgrasp with $cxx ($san) in $bd" >&2
start=$(date +%s)
cmake -S "$root" -B "$bd" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DCMAKE_CXX_FLAGS="$san" \
  -DCMAKE_EXE_LINKER_FLAGS="$san" -DCMAKE_SHARED_LINKER_FLAGS="$san" \
  -DTEAMGRASP_BUILD_TESTS=OFF -DTEAMGRASP_BUILD_BENCH=OFF -DTEAMGRASP_MPI=OFF -DTEAMGRASP_STATIC_PLAN=OFF >/dev/null
if ! cmake --build "$bd" -j2 --target teamgrasp teamgrasp-offline >"$bd/build.log" 2>&1; then
  tail -40 "$bd/build.log" >&2
  echo "asan: the build failed (log: $bd/build.log)" >&2
  exit 1
fi
echo "asan: built in $(( $(date +%s) - start )) s; running test_long_arms against it" >&2
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
TEAMGRASP_TEST_CLI="$bd/bin/teamgrasp" "$normal/bin/test_long_arms" --gtest_color=no
echo "asan: long arms clean under AddressSanitizer and UBSan" >&2
