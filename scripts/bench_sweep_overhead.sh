#!/usr/bin/env bash
# What surrounds a run in a sweep (docs/performance.md, "Sweeps"): the paper scenario swept over
# K_p at POINTS points, with folders (the default) and results only (keep_runs: false), at
# --jobs 1 and --jobs 2. For each: the sweep's wall time, the runs' own time (the sum of
# results.csv's wall_time_s), the overhead (wall x jobs / sum - 1), the files and bytes written.
#   scripts/bench_sweep_overhead.sh [DELTA_SIM] [POINTS]   (defaults: build/release/apps/delta-sim, 10000)
# About 3 minutes at 10,000 points on a 2-core machine. Needs GNU time (Debian: time).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
delta_sim="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
points="${2:-10000}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) before the benchmark; $points points"
for keep_runs in true false; do
  printf '{"base": "%s", "keep_runs": %s, "parameters": {"controller.kp": {"from": 1000, "to": 3000, "steps": %d}}}\n' \
    "$root/data/paper.json" "$keep_runs" "$points" > "$work/sweep-$keep_runs.json"
  for jobs in 1 2; do
    out="$work/out-$keep_runs-$jobs"
    /usr/bin/time -f "%e" -o "$work/wall" "$delta_sim" sweep "$work/sweep-$keep_runs.json" --jobs "$jobs" --quiet --out "$out"
    wall=$(cat "$work/wall")
    # The runs' own time: the wall_time_s column of results.csv (found by its header).
    runs=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "wall_time_s") c = i; next } { s += $c } END { printf "%.3f", s }' \
      "$out/results.csv")
    files=$(find "$out" -type f | wc -l)
    bytes=$(du -sb "$out" | cut -f1)
    row_bytes=$(( $(wc -c < "$out/results.csv") / points ))
    mode=$([ "$keep_runs" = true ] && echo "folders" || echo "results only")
    awk -v m="$mode" -v j="$jobs" -v w="$wall" -v r="$runs" -v f="$files" -v b="$bytes" -v rb="$row_bytes" 'BEGIN {
      printf "%-13s --jobs %d: wall %7.2f s, runs %8.2f s, overhead %+5.1f %%, %6d files, %6.1f MB, %d bytes per results.csv row\n",
             m, j, w, r, (w * j / r - 1) * 100, f, b / 1e6, rb }'
    rm -rf "$out"
  done
done
