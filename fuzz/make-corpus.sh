#!/usr/bin/env bash
# Regenerates the fuzzers' seed corpus from the current formats into
# build-fuzz/corpus/ (git-ignored; nothing generated is committed):
#   corpus/cache/    a coarse chair cache (precompute --resolution coarse --seed 1)
#                    and small caches of fuzz/seeds/problem/tiny*.json
#   corpus/problem/  every example's problem file (mode byte 0) and every robot
#                    description (mode byte 1), plus fuzz/seeds/problem/*
# Usage: fuzz/make-corpus.sh [TEAMGRASP_BINARY]   (default: build-cache/bin/teamgrasp,
# else build/bin/teamgrasp; it is built with the normal build when missing)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="$root/build-fuzz/corpus"
bin="${1:-}"
if [[ -z "$bin" ]]; then
  for b in "$root/build-cache/bin/teamgrasp" "$root/build/bin/teamgrasp"; do
    [[ -x "$b" ]] && { bin="$b"; break; }
  done
fi
if [[ -z "$bin" ]]; then
  cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$root/build" -j2 --target teamgrasp >/dev/null
  bin="$root/build/bin/teamgrasp"
fi
rm -rf "$out/cache" "$out/problem"
mkdir -p "$out/cache" "$out/problem"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# Caches of the current format.
pc() { "$bin" precompute "$@" --resolution coarse --seed 1 --threads 2 >/dev/null; }
pc "$root/examples/chair/problem.json" -o "$out/cache/chair_coarse.tgc"
# Small caches (13-25 kB) keep the fuzzer fast: fuzz/seeds/problem/tiny*.json.
pc "$root/fuzz/seeds/problem/tiny.json" -o "$out/cache/tiny_cap4.tgc" --cap 4
pc "$root/fuzz/seeds/problem/tiny.json" -o "$out/cache/tiny_cap2_noregrasp.tgc" --cap 2 --skip-regrasp
pc "$root/fuzz/seeds/problem/tiny_mixed.json" -o "$out/cache/tiny_mixed_cap4.tgc" --cap 4
pc "$root/fuzz/seeds/problem/tiny_mixed.json" -o "$out/cache/tiny_mixed_cap7.tgc" --cap 7
for f in "$root"/fuzz/seeds/cache/*; do [[ -f "$f" ]] && cp "$f" "$out/cache/"; done

# Problem files (mode byte 0) and robot descriptions (mode byte 1).
n=0
for f in "$root"/examples/*/problem.json "$root"/fuzz/seeds/problem/*.json; do
  [[ -f "$f" ]] || continue
  # As the fuzzer lays files out: the problem in p/, the robots in robots/youbot/.
  { printf '\x00'; sed 's#"\(\.\./\)*examples/robots/#"../robots/#; s#"\.\./\.\./\.\./examples/robots/#"../robots/#' "$f"; } > "$out/problem/problem_$n"; n=$((n + 1))
done
for f in "$root"/examples/robots/*/*.urdf "$root"/fuzz/seeds/problem/*.urdf; do
  [[ -f "$f" ]] || continue
  { printf '\x01'; cat "$f"; } > "$out/problem/urdf_$n"; n=$((n + 1))
done
echo "corpus: $(ls "$out/cache" | wc -l) caches ($(du -sh "$out/cache" | cut -f1)), $(ls "$out/problem" | wc -l) problem/URDF seeds in $out"
