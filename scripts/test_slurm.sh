#!/usr/bin/env bash
# The Slurm recipe on a real single-node Slurm: starts it (scripts/slurm_local.sh), submits
# examples/kp-sweep.json as a 4-task job array plus the dependent merge (examples/slurm-submit.sh),
# waits, checks the merged results.csv against the same sweep run in one process; then the
# million-point study (examples/million-sweep.json, results only) scaled down to POINTS points
# as 4 tasks and a merge; stops Slurm.
#   [POINTS=10000] scripts/test_slurm.sh [DELTA_SIM]   (default build/release/apps/delta-sim; POINTS 400)
# Exit 0 on success, 77 (skipped) without root or without slurm-wlm/munge, 1 on a failed check.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export DELTA_SIM="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
[ "$(id -u)" -eq 0 ] || { echo "test_slurm: needs root: skipped"; exit 77; }
for tool in slurmctld slurmd munged sbatch; do
  command -v "$tool" >/dev/null || { echo "test_slurm: $tool missing (apt-get install slurm-wlm munge): skipped"; exit 77; }
done
work="$(mktemp -d)"
cleanup() { bash "$root/scripts/slurm_local.sh" stop "$work/slurm"; rm -rf "$work"; }
trap cleanup EXIT
fail() {
  echo "test_slurm: FAILED: $*" >&2
  tail -n 5 "$work"/slurm/log/*.log "$work"/out/slurm-*.out >&2 2>/dev/null || true
  exit 1
}
started=$(date +%s.%N)
eval "$(bash "$root/scripts/slurm_local.sh" start "$work/slurm")"
elapsed() { awk -v a="$started" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
wait_for_queue() {  # wait_for_queue SECONDS WHAT: until Slurm's queue is empty, or fail
  for _ in $(seq 1 $(( $1 * 10 ))); do
    [ -z "$(squeue -h)" ] && return 0
    sleep 0.1
  done
  fail "$2 still queued after $1 s: $(squeue -h)"
}
echo "test_slurm: Slurm up in $(elapsed) s: $(sinfo -h -o '%P %D node(s) %c CPUs %t')"

bash "$root/examples/slurm-submit.sh" "$root/examples/kp-sweep.json" "$work/out" 4
wait_for_queue 60 "jobs"
echo "test_slurm: jobs done $(elapsed) s after the start"

merged="$work/out/results.csv"
[ -f "$merged" ] || fail "no merged results.csv"
[ "$(tail -n +2 "$merged" | wc -l)" -eq 9 ] || fail "expected 9 rows: $(cat "$merged")"
[ "$(ls -d "$work"/out/shard-* | wc -l)" -eq 4 ] || fail "expected 4 shard folders"
grep -q ',ok,' "$merged" || fail "no ok row"
! grep -qv -e '^run,' -e ',ok,' "$merged" || fail "a row is not ok: $(grep -v ',ok,' "$merged")"
# The same sweep in one process gives the same table (wall_time_s aside).
"$DELTA_SIM" sweep "$root/examples/kp-sweep.json" --out "$work/whole" --quiet
[ "$(sed -n 1p "$merged" | cut -d, -f12)" = wall_time_s ] || fail "column 12 is not wall_time_s"
strip() { cut -d, -f1-11,13 "$1"; }   # no quoted commas here: every error cell is empty
[ "$(strip "$merged")" = "$(strip "$work/whole/results.csv")" ] || fail "merged table differs from the unsharded sweep"
echo "test_slurm: merged results.csv (9 rows) equals the unsharded sweep"
cut -d, -f1-4,8 "$merged"

# The million-point study, scaled down: results only, 4 tasks and the merge.
points="${POINTS:-400}"
jq --arg base "$root/data/paper.json" --argjson n "$points" '.base = $base | .samples = $n' \
  "$root/examples/million-sweep.json" > "$work/million.json"
study_started=$(date +%s.%N)
bash "$root/examples/slurm-submit.sh" "$work/million.json" "$work/million" 4
wait_for_queue 300 "the study's jobs"
study=$(awk -v a="$study_started" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
merged="$work/million/results.csv"
[ -f "$merged" ] || fail "the study has no merged results.csv"
[ "$(tail -n +2 "$merged" | wc -l)" -eq "$points" ] || fail "expected $points rows, got $(tail -n +2 "$merged" | wc -l)"
[ "$(head -n 1 "$merged" | awk -F, '{ print $NF }')" = config_hash ] || fail "results only: the last column is not config_hash"
[ "$(tail -n +2 "$merged" | grep -c ',ok,')" -eq "$points" ] || fail "not every point of the study is ok"
[ -z "$(find "$work"/million/shard-* -mindepth 1 -maxdepth 1 -type d)" ] || fail "results only, yet a shard has run folders"
# Any point comes back alone, stating the hash its row holds.
row=$(sed -n 2p "$merged")
"$DELTA_SIM" sweep "$work/million.json" --point "${row%%,*}" --out "$work/point" --quiet
[ "$(jq -r .config_hash "$work/point/summary.json")" = "${row##*,}" ] || fail "--point ${row%%,*} states another config_hash"
echo "test_slurm: the study, $points points results only in 4 tasks, merged in $study s: $(wc -c < "$merged") bytes, $(find "$work/million" -type f | wc -l) files"
echo "test_slurm: 2 passed, 0 failed"
