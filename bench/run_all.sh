#!/usr/bin/env bash
# bench/run_all.sh [DIR]: every table of bench/README.md's "Latest measured
# tables", one benchmark at a time (about 45 minutes on the project's 2-core
# machine; run it on an otherwise idle machine). Each benchmark writes its
# JSON under DIR/<name>/ and its output to DIR/<name>.log; DIR/times.log has
# each one's start, end, wall time and peak memory. Needs the build
# (bash scripts/build.sh) and scripts/install-deps.sh --bench (MiniZinc for
# csp, /usr/bin/time for the times log).
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-out/all}
mkdir -p "$out"
bench=build/bin/teamgrasp-bench
for exe in "$bench" build/bin/bench_ik build/bin/bench_kernels build/bin/bench_online build/bin/bench_planner; do
  [ -x "$exe" ] || { echo "run_all.sh: $exe is not built: run bash scripts/build.sh first" >&2; exit 2; }
done
[ -x /usr/bin/time ] || { echo "run_all.sh: /usr/bin/time is missing: run bash scripts/install-deps.sh --bench" >&2; exit 2; }
echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(date -u +%FT%TZ)" >> "$out/times.log"
failed=0
step() {
  local name=$1
  shift
  echo "=== $name start $(date +%H:%M:%S)" | tee -a "$out/times.log"
  /usr/bin/time -f "%e s wall, %M kB peak" -o "$out/$name.time" "$@" > "$out/$name.log" 2>&1
  local rc=$?
  [ "$rc" = 0 ] || failed=1
  echo "=== $name end $(date +%H:%M:%S), exit $rc, $(cat "$out/$name.time" 2>/dev/null)" | tee -a "$out/times.log"
}
step online "$bench" --out "$out/online" online
step ik "$bench" --out "$out/ik" ik --repetitions 1
step hard "$bench" --out "$out/hard" hard
step scaling "$bench" --out "$out/scaling" scaling --resolution default --cap 10
step csp "$bench" --out "$out/csp" csp --only 'chair-coarse|hard/' --repetitions 1 --cap 10
step csp-default "$bench" --out "$out/csp-default" csp --only chair-default --repetitions 1 --cap 60
step paper "$bench" --out "$out/paper" paper --runs 10
step precompute "$bench" --out "$out/precompute" precompute --repetitions 3
step render "$bench" --out "$out/render" render
step regrasp "$bench" --out "$out/regrasp" regrasp --repetitions 5
step collision "$bench" --out "$out/collision" collision --repetitions 3
step motion "$bench" --out "$out/motion" motion --repetitions 5
mkdir -p "$out/kernels"
step kernels build/bin/bench_kernels --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/kernels/kernels.json" --benchmark_out_format=json
echo "=== all done $(date +%H:%M:%S)" | tee -a "$out/times.log"
exit $failed
