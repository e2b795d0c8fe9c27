#!/usr/bin/env bash
# Builds the fuzz targets (clang-14, libFuzzer, ASan + UBSan) in build-fuzz/,
# regenerates the seed corpus (fuzz/make-corpus.sh), replays it and the saved
# reproducers of fixed findings (fuzz/findings/cache-*), then runs each
# target for SECONDS (default 60), one after the other on one core.
# Exits non-zero on any finding; reproducers land in build-fuzz/artifacts/.
#   fuzz/run.sh [SECONDS]
# Environment: FUZZ_TARGETS (default "fuzz_cache fuzz_problem"), FUZZ_JOBS
# (libFuzzer -jobs, default 1: one process, one core), FUZZ_SEED (libFuzzer's
# -seed, default 1, so that a run can be repeated; 0 draws one), FUZZ_RUNS
# (stop after that many executions, whichever of it and SECONDS comes first;
# default: no count). CI runs a fixed seed and count, the same inputs every time.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
secs="${1:-60}"
targets="${FUZZ_TARGETS:-fuzz_cache fuzz_problem}"
bd="$root/build-fuzz"
cxx="${CXX_FUZZ:-clang++-14}"
command -v "$cxx" >/dev/null || { echo "fuzz: $cxx not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }

echo "fuzz: building in $bd" >&2
cmake -S "$root/fuzz" -B "$bd" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
cmake --build "$bd" -j2 >/dev/null
bash "$root/fuzz/make-corpus.sh" >&2

mkdir -p "$bd/artifacts" "$bd/work"
cd "$bd"  # libFuzzer's -jobs writes fuzz-N.log into the current folder
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in $targets; do
  kind="${t#fuzz_}"
  # Replays read every seed whole; fuzzing mutates inputs of at most 64 kB (the
  # small caches and the problem files; the chair's cache is cut to 64 kB there).
  case "$kind" in
    cache) opts=(-timeout=30 -rss_limit_mb=3072) ;;
    problem) opts=(-timeout=30 -rss_limit_mb=3072 -dict="$root/fuzz/problem.dict") ;;
  esac
  # Replay: the seed corpus and the reproducers of fixed findings, each input once.
  rm -rf "$bd/replay/$kind" && mkdir -p "$bd/replay/$kind"
  cp "$bd/corpus/$kind"/* "$bd/replay/$kind/"
  shopt -s nullglob
  for f in "$root"/fuzz/findings/"$kind"-*; do cp "$f" "$bd/replay/$kind/"; done
  shopt -u nullglob
  echo "fuzz: $t: replaying $(ls "$bd/replay/$kind" | wc -l) inputs" >&2
  if ! "$bd/bin/$t" "${opts[@]}" -max_len=1048576 -runs=0 -artifact_prefix="$bd/artifacts/$t-" "$bd/replay/$kind" \
      >"$bd/$t.replay.log" 2>&1; then
    echo "fuzz: $t: the corpus replay found a problem (log: $bd/$t.replay.log)" >&2
    tail -40 "$bd/$t.replay.log" >&2
    status=1
    continue
  fi
  # Fuzz: a working corpus that grows from the seeds (kept between runs).
  mkdir -p "$bd/work/$kind"
  rm -f fuzz-0.log
  echo "fuzz: $t: fuzzing for $secs s" >&2
  st=0
  if ! "$bd/bin/$t" "${opts[@]}" -max_len=65536 -max_total_time="$secs" -seed="${FUZZ_SEED:-1}" ${FUZZ_RUNS:+-runs="$FUZZ_RUNS"} -print_final_stats=1 -jobs="${FUZZ_JOBS:-1}" -workers=1 \
      -artifact_prefix="$bd/artifacts/$t-" "$bd/work/$kind" "$bd/corpus/$kind" >"$bd/$t.log" 2>&1; then
    st=1
  fi
  # With -jobs libFuzzer writes the job's output to fuzz-N.log in the current folder.
  if [[ -f fuzz-0.log ]]; then
    cat fuzz-0.log >>"$bd/$t.log"
    rm -f fuzz-0.log
  fi
  if grep -qE "ERROR: libFuzzer|ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer|fuzz_(cache|problem): unexpected" "$bd/$t.log"; then
    st=1
  fi
  if [[ $st -ne 0 ]]; then
    status=1
    echo "fuzz: $t: FINDING (log: $bd/$t.log; reproducers in $bd/artifacts/)" >&2
    grep -E "ERROR|runtime error|unexpected|SUMMARY" "$bd/$t.log" | head -20 >&2
  else
    echo "fuzz: $t: $(grep -E '^#[0-9]+' "$bd/$t.log" | tail -1)" >&2
  fi
done
exit $status
