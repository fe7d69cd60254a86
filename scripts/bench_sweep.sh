#!/usr/bin/env bash
# Sweep throughput and memory (docs/performance.md, "Sweeps"):
#  1. runs per second of the paper scenario (5 s at 1 kHz, summaries only) with --jobs 1 and
#     --jobs 2, side by side in one hyperfine invocation (medians), and their ratio;
#  2. the wall time and peak resident memory (/usr/bin/time -v) of sweeps of 100, 1,000 and
#     3,000 points: memory should not grow with the number of points.
#   scripts/bench_sweep.sh [DELTA_SIM] [POINTS]     (defaults: build/release/apps/delta-sim, 200)
# Needs hyperfine and GNU time (Debian: hyperfine, time).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
delta_sim="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
points="${2:-200}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
make_sweep() {  # make_sweep FILE N: the paper scenario, K_p over N evenly spaced values
  printf '{"base": "%s", "parameters": {"controller.kp": {"from": 1000, "to": 3000, "steps": %d}}}\n' \
    "$root/data/paper.json" "$2" > "$1"
}
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) before the benchmark"

make_sweep "$work/throughput.json" "$points"
hyperfine --warmup 1 --runs 10 --export-json "$work/hyperfine.json" \
  --prepare "rm -rf $work/out" \
  -n "jobs=1" "$delta_sim sweep $work/throughput.json --jobs 1 --quiet --out $work/out" \
  -n "jobs=2" "$delta_sim sweep $work/throughput.json --jobs 2 --quiet --out $work/out"
jq -r --argjson n "$points" '
  .results as $r
  | ($r[] | "\(.command): median \(.median * 1000 | round) ms for \($n) runs = \($n / .median | . * 10 | round / 10) runs/s"),
    "speed-up jobs=2 / jobs=1: \($r[0].median / $r[1].median | . * 100 | round / 100)x"' "$work/hyperfine.json"

for n in 100 1000 3000; do
  make_sweep "$work/size-$n.json" "$n"
  rm -rf "$work/out"
  /usr/bin/time -v "$delta_sim" sweep "$work/size-$n.json" --quiet --out "$work/out" 2> "$work/time-$n.txt"
  wall=$(grep 'Elapsed (wall clock)' "$work/time-$n.txt" | awk '{print $NF}')
  rss=$(grep 'Maximum resident set size' "$work/time-$n.txt" | awk '{print $NF}')
  rows=$(($(wc -l < "$work/out/results.csv") - 1))
  echo "$n points (default jobs): wall $wall, peak resident $((rss / 1024)) MB, results.csv rows $rows"
done
echo "machine: load average $(cut -d' ' -f1-3 /proc/loadavg) after"
