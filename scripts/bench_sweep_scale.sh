#!/usr/bin/env bash
# A million-point study's own costs, apart from its runs (docs/performance.md, "Sweeps"):
#  1. the up-front check of every point of examples/million-sweep.json (10^6 Latin-hypercube points
#     over six parameters): `delta-sim validate`, and the first seconds of a `sweep` (the check
#     with each point's config hash, until the manifest is written): wall time and peak memory;
#  2. `--merge` of SHARDS results-only shards of that design, POINTS points in all: the shards are
#     run for real first, with the runs shortened to 20 ms of simulated time (a row is a row: the
#     merge reads rows, not runs), then merged; wall time, peak memory and bytes.
#   scripts/bench_sweep_scale.sh [DELTA_SIM] [POINTS] [SHARDS] [PREVIOUS_DELTA_SIM]
#   (defaults: build/release/apps/delta-sim, 1000000, 100; with PREVIOUS_DELTA_SIM, another build
#   merges the same shards too, the two alternating three times, for a side-by-side ratio)
# About 6 minutes on a 2-core machine at the defaults (most of it running the shards). Needs GNU time.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
delta_sim="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
points="${2:-1000000}"
shards="${3:-100}"
previous="${4:+$(realpath "$4")}"
work="$(mktemp -d)"
trap 'kill "$(jobs -p)" 2>/dev/null || true; rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) before the benchmark"

# The study's design at `points` points (the file's own base, by absolute path).
jq --arg base "$root/data/paper.json" --argjson n "$points" '.base = $base | .samples = $n' \
  "$root/examples/million-sweep.json" > "$work/study.json"

/usr/bin/time -f "%e %M" -o "$work/validate" "$delta_sim" validate "$work/study.json" > /dev/null 2>&1
read -r wall kb < "$work/validate"
echo "validate, $points points:        $wall s, $((kb / 1024)) MB peak"

# A sweep's check: from its start until it writes its manifest (after checking every point).
start=$(date +%s.%N)
"$delta_sim" sweep "$work/study.json" --quiet --out "$work/check" 2>/dev/null &
pid=$!
while [ ! -f "$work/check/sweep-manifest.json" ]; do
  kill -0 "$pid" 2>/dev/null || { echo "the sweep ended before its manifest" >&2; exit 1; }
  sleep 0.05
done
checked=$(date +%s.%N)
peak=$(awk '/VmHWM/ { print int($2 / 1024) }' "/proc/$pid/status")
kill -INT "$pid"; wait "$pid" || true
awk -v a="$start" -v b="$checked" -v n="$points" -v m="$peak" \
  'BEGIN { printf "sweep check, %d points:     %.2f s, %d MB peak by then\n", n, b - a, m }'
rm -rf "$work/check"

# The shards, run for real with short runs, then merged.
# The base inlined (the paper's config reads no files) with 20 ms runs.
jq --slurpfile base "$root/data/paper.json" '.base = ($base[0] + {duration: 0.02, metrics: {settle_time: 0.01}})' \
  "$work/study.json" > "$work/short.json"
start=$(date +%s.%N)
for ((k = 0; k < shards; ++k)); do
  "$delta_sim" sweep "$work/short.json" --shard "$k/$shards" --quiet --out "$work/shard-$k"
done
ran=$(date +%s.%N)
awk -v a="$start" -v b="$ran" -v s="$shards" 'BEGIN { printf "ran %d shards of 20 ms runs:   %.1f s\n", s, b - a }'
/usr/bin/time -f "%e %M" -o "$work/merge" "$delta_sim" sweep --merge "$work"/shard-* --quiet --out "$work/merged"
read -r wall kb < "$work/merge"
rows=$(($(wc -l < "$work/merged/results.csv") - 1))
ok=$(grep -c ',ok,' "$work/merged/results.csv" || true)
bytes=$(wc -c < "$work/merged/results.csv")
echo "merge of $shards shards, $rows rows ($ok ok): $wall s, $((kb / 1024)) MB peak, results.csv $((bytes / 1000000)) MB ($((bytes / rows)) bytes a row)"
if [ -n "$previous" ]; then  # the same shards merged by both builds, alternating
  for round in 1 2 3; do
    for build in "$delta_sim" "$previous"; do
      rm -rf "$work/merged"
      /usr/bin/time -f "%e %M" -o "$work/merge" "$build" sweep --merge "$work"/shard-* --quiet --out "$work/merged" || true
      read -r wall kb < "$work/merge"
      echo "merge, round $round, $([ "$build" = "$delta_sim" ] && echo this build || echo the previous): $wall s, $((kb / 1024)) MB peak"
    done
  done
fi
