#!/usr/bin/env bash
# The control tick's cost, this build beside another, alternating so that both see the same load.
#
#   BASELINE=/path/to/other/delta_sim_bench bash scripts/bench_tick.sh [rounds]
#
# Each round runs the paper scenario's compute-only benchmarks (BM_PaperRigidPlant and
# BM_PaperLumpedPlant: 5 s at 1 ms, controller + trajectory + plant, no log) five times in each
# binary and keeps the median; the script prints the median over rounds (ms per 5 s run, and µs per
# tick) and, with a baseline, baseline / this (> 1: this build is faster). Build the baseline from an
# older commit in a worktree, e.g.
#   git worktree add /tmp/old <commit> && cmake --preset release -S /tmp/old -B /tmp/old/build/release \
#     && cmake --build /tmp/old/build/release --target delta_sim_bench
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
current=${CURRENT:-build/release/bench/delta_sim_bench}
baseline=${BASELINE:-}
[[ -x $current ]] || { echo "bench_tick.sh: $current is not built (cmake --build build/release --target delta_sim_bench)" >&2; exit 2; }
[[ -z $baseline || -x $baseline ]] || { echo "bench_tick.sh: BASELINE=$baseline is not an executable" >&2; exit 2; }

filter='BM_Paper(Rigid|Lumped)Plant$'
declare -A times
run() {  # binary label
  while read -r name value; do
    times["$2 $name"]+="$value "
  done < <("$1" --benchmark_filter="$filter" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
             --benchmark_format=csv 2>/dev/null | awk -F, '$1 ~ /_median"?$/ {gsub(/"/, "", $1); sub(/_median$/, "", $1); print $1, $4}')
}
median() { tr ' ' '\n' | grep . | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for ((k = 1; k <= rounds; ++k)); do
  [[ -n $baseline ]] && run "$baseline" baseline
  run "$current" current
done
printf '%-22s %12s %12s %10s\n' benchmark "this [ms]" "base [ms]" "base/this"
for name in BM_PaperRigidPlant BM_PaperLumpedPlant; do
  now=$(echo "${times["current $name"]}" | median)
  if [[ -n $baseline ]]; then
    before=$(echo "${times["baseline $name"]}" | median)
    printf '%-22s %12.3f %12.3f %10.2f\n' "$name" "$now" "$before" "$(echo "$before / $now" | bc -l)"
  else
    printf '%-22s %12.3f %12s %10s\n' "$name" "$now" - -
  fi
done
echo "(ms per 5 s run of 5000 ticks; medians of $rounds rounds of 5 repetitions; load average now $(cut -d' ' -f1-3 /proc/loadavg))"
