#!/usr/bin/env bash
# The MPI precompute (teamgrasp-precompute-mpi) against the single-process one:
#  - mpirun -n 2 and -n 3 give a cache byte-identical to teamgrasp precompute's;
#  - a rank whose variable has no value fails the run with its rank's error (exit 1), no cache;
#  - a rank killed mid-run fails the run and leaves no cache and no temporary file;
#  - an output folder that does not exist is refused before any work (exit 2).
# Usage: check_mpi.sh TEAMGRASP TEAMGRASP_PRECOMPUTE_MPI MPIEXEC SOURCE_DIR
set -uo pipefail
tg="$1"; mpi="$2"; mpiexec="$3"; src="$4"
# Root (developers, CI) needs --allow-run-as-root; 3 ranks on 2 cores need --oversubscribe.
# Containers often forbid cross-memory attach: copy through shared memory instead.
export OMPI_MCA_btl_vader_single_copy_mechanism=none
run_mpi() { local n="$1"; shift; "$mpiexec" --allow-run-as-root --oversubscribe -n "$n" "$mpi" "$@"; }
work="$(mktemp -d /tmp/teamgrasp-mpi-XXXXXX)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
mkdir -p "$work/robots/youbot" "$work/chair"
cp "$src/examples/robots/youbot/youbot.urdf" "$work/robots/youbot/"
cp "$src/examples/chair/problem.json" "$work/chair/problem.json"
P="$work/chair/problem.json"

"$tg" precompute "$P" -o "$work/one.tgc" --resolution coarse > "$work/one.log" 2>&1 || fail "single-process precompute: $(cat "$work/one.log")"
for n in 2 3; do
  run_mpi "$n" "$P" -o "$work/mpi$n.tgc" --resolution coarse > "$work/mpi$n.log" 2>&1 || fail "mpirun -n $n: $(cat "$work/mpi$n.log")"
  cmp "$work/one.tgc" "$work/mpi$n.tgc" || fail "mpirun -n $n: the cache differs from the single-process one"
  grep -q "precompute on $n MPI ranks" "$work/mpi$n.log" || fail "mpirun -n $n: no report: $(cat "$work/mpi$n.log")"
  echo "ok: mpirun -n $n: byte-identical ($(stat -c %s "$work/mpi$n.tgc") bytes)"
done
# With --threads 1 per rank, too.
run_mpi 2 "$P" -o "$work/mpi2t1.tgc" --resolution coarse --threads 1 > /dev/null 2>&1 || fail "mpirun -n 2 --threads 1"
cmp "$work/one.tgc" "$work/mpi2t1.tgc" || fail "mpirun -n 2 --threads 1: the cache differs"

# seat_to_A1 3 m up, out of reach: its variables (3, 4, 5) lie on both ranks.
python3 - "$P" "$work/chair/unreachable.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["operations"][1]["pose"] = [1.6, 0, 3.0, 0, 0, 0]
json.dump(d, open(sys.argv[2], "w"))
PY
run_mpi 2 "$work/chair/unreachable.json" -o "$work/unreach.tgc" --resolution coarse > "$work/unreach.log" 2>&1
rc=$?
[[ $rc -eq 1 ]] || fail "a rank with no value: exit $rc, expected 1: $(cat "$work/unreach.log")"
grep -Eq 'rank [01]: no solution: operation "seat_to_A1", input "[A-Za-z0-9_]+": no value' "$work/unreach.log" || fail "the failing rank's error is not reported: $(cat "$work/unreach.log")"
[[ ! -e "$work/unreach.tgc" ]] || fail "a failed run left a cache"
echo "ok: a failing rank fails the run with its error (exit 1)"

# A rank killed mid-run (the default resolution takes seconds).
run_mpi 2 "$P" -o "$work/killed.tgc" > "$work/killed.log" 2>&1 &
job=$!
victim=""
for _ in $(seq 1 200); do
  for p in $(pgrep -f "$mpi" 2>/dev/null); do
    if tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then victim="$p"; fi
  done
  [[ -n "$victim" ]] && break
  sleep 0.05
done
[[ -n "$victim" ]] || fail "rank 1 never started"
sleep 1
kill -9 "$victim" 2>/dev/null
wait "$job"
rc=$?
[[ $rc -ne 0 ]] || fail "a killed rank: mpirun exited 0"
[[ ! -e "$work/killed.tgc" ]] || fail "a killed rank left a cache under the output name"
ls "$work" | grep -q 'killed.tgc.tmp' && fail "a killed rank left a temporary file: $(ls "$work")"
echo "ok: a killed rank fails the run (exit $rc), no cache, no temporary file"

run_mpi 2 "$P" -o "$work/no/such/folder/x.tgc" --resolution coarse > "$work/nofolder.log" 2>&1
rc=$?
[[ $rc -eq 2 ]] || fail "an output in a missing folder: exit $rc, expected 2: $(cat "$work/nofolder.log")"
echo "ok: an output in a missing folder is refused (exit 2)"
