#!/usr/bin/env bash
# The offline stage at scale (bench/README.md, "precompute at scale"): for each
# problem, the wall time and peak memory of `teamgrasp precompute` in one
# process and of `mpirun -n RANKS teamgrasp-precompute-mpi` (the same cores,
# so the ratio shows the overhead, not a speed-up), checking that both caches
# are byte-identical; then, for the first problem, one operation turned by
# 0.2 rad about z and the time of a full precompute against `--reuse`.
# Usage: bench/precompute_scale.sh OUT_DIR PROBLEM.json... (env: RANKS=2,
# RESOLUTION=default, BIN=build/bin). The problems of the scaling table come
# from `teamgrasp-bench --out D scaling --sizes 50 100 --chains-only`
# (D/scaling/chain-N/problem.json).
set -euo pipefail
out="$1"; shift
bin="${BIN:-$(cd "$(dirname "$0")/.." && pwd)/build/bin}"
ranks="${RANKS:-2}"; res="${RESOLUTION:-default}"
mkdir -p "$out"
export OMPI_MCA_btl_vader_single_copy_mechanism=none
measure() {  # name, command...: prints "name seconds peak_kB"
  local name="$1"; shift
  /usr/bin/time -f "%e %M" -o "$out/$name.time" "$@" > "$out/$name.log" 2> "$out/$name.err"
  echo "$name $(cat "$out/$name.time")"
}
first=""
for p in "$@"; do
  n="$(basename "$(dirname "$p")")"
  [[ -z "$first" ]] && first="$p"
  measure "$n-one" "$bin/teamgrasp" precompute "$p" -o "$out/$n.tgc" --resolution "$res"
  measure "$n-mpi$ranks" mpirun --allow-run-as-root -n "$ranks" "$bin/teamgrasp-precompute-mpi" "$p" -o "$out/$n-mpi.tgc" --resolution "$res"
  grep "^ranks" "$out/$n-mpi$ranks.log" || true
  cmp "$out/$n.tgc" "$out/$n-mpi.tgc" && echo "$n: byte-identical"
done
n="$(basename "$(dirname "$first")")"
changed="$(dirname "$first")/problem-turned.json"
python3 - "$first" "$changed" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); k = len(d["operations"]) // 2
d["operations"][k]["pose"][5] += 0.2
json.dump(d, open(sys.argv[2], "w"))
PY
measure "$n-turned-full" "$bin/teamgrasp" precompute "$changed" -o "$out/$n-turned-full.tgc" --resolution "$res"
measure "$n-turned-reuse" "$bin/teamgrasp" precompute "$changed" -o "$out/$n-turned-reuse.tgc" --resolution "$res" --reuse "$out/$n.tgc"
grep "^reuse" "$out/$n-turned-reuse.log"
cmp "$out/$n-turned-full.tgc" "$out/$n-turned-reuse.tgc" && echo "$n turned: --reuse byte-identical to the full precompute"
