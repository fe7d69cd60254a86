#!/usr/bin/env bash
# Library benchmarks of this build beside another build's, alternating so that both see the same
# load, each figure the median over rounds of the median of five repetitions.
#
#   BASELINE=/path/to/other/delta_sim_bench bash scripts/bench_compare.sh tick|log [rounds]
#
#   tick  the control tick: the paper scenario's compute-only benchmarks (BM_PaperRigidPlant,
#         BM_PaperLumpedPlant: 5 s at 1 ms, controller + trajectory + plant, no log), ms per run
#   log   the log writer (BM_LogWriter*: the paper's 5,001 rows written to /tmp), CPU µs per row
#
# With a baseline it prints base / this (> 1: this build is faster). Build the baseline from an
# older commit in a worktree, e.g.
#   git worktree add /tmp/old <commit> && cmake --preset release -S /tmp/old -B /tmp/old/build/release \
#     -DDELTA_BUILD_BENCHMARKS=ON && cmake --build /tmp/old/build/release --target delta_sim_bench
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-}
rounds=${2:-5}
case "$what" in
  tick) filter='BM_Paper(Rigid|Lumped)Plant$'; unit=ms ;;
  log)  filter='BM_LogWriter'; unit='µs/row' ;;
  *) echo "usage: BASELINE=other/delta_sim_bench bash scripts/bench_compare.sh tick|log [rounds]" >&2; exit 2 ;;
esac
current=${CURRENT:-build/release/bench/delta_sim_bench}
baseline=${BASELINE:-}
[[ -x $current ]] || { echo "bench_compare.sh: $current is not built (cmake --build build/release --target delta_sim_bench)" >&2; exit 2; }
[[ -z $baseline || -x $baseline ]] || { echo "bench_compare.sh: BASELINE=$baseline is not an executable" >&2; exit 2; }

declare -A times
names=()
run() {  # binary label
  # CSV: name, iterations, real_time [ms], ..., and for the writer the counter cpu_s_per_row last.
  while read -r name value; do
    [[ -n ${times["$2 $name"]+x} ]] || { [[ $2 == current ]] && names+=("$name"); }
    times["$2 $name"]+="$value "
  done < <("$1" --benchmark_filter="$filter" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
             --benchmark_format=csv 2>/dev/null |
           awk -F, -v what="$what" '$1 ~ /_median"?$/ {gsub(/"/, "", $1); sub(/_median$/, "", $1);
                                    print $1, (what == "log" ? $NF * 1e6 : $3)}')
}
median() { tr ' ' '\n' | grep . | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for ((k = 1; k <= rounds; ++k)); do
  [[ -n $baseline ]] && run "$baseline" baseline
  run "$current" current
done
printf '%-40s %12s %12s %10s\n' benchmark "this [$unit]" "base [$unit]" "base/this"
for name in "${names[@]}"; do
  now=$(echo "${times["current $name"]}" | median)
  if [[ -n $baseline && -n ${times["baseline $name"]+x} ]]; then
    before=$(echo "${times["baseline $name"]}" | median)
    printf '%-40s %12.3f %12.3f %10.2f\n' "$name" "$now" "$before" "$(echo "$before / $now" | bc -l)"
  else
    printf '%-40s %12.3f %12s %10s\n' "$name" "$now" - -
  fi
done
echo "(medians of $rounds rounds of 5 repetitions; load average now $(cut -d' ' -f1-3 /proc/loadavg))"
