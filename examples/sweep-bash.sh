#!/usr/bin/env bash
# A sweep as a plain shell loop: one `delta-sim run --set ...` per value, one folder per run,
# then jq gathers the summaries into a CSV table.
#   examples/sweep-bash.sh [OUT]        (default OUT: out/sweep-bash)
# DELTA_SIM names the executable (default: delta-sim on PATH).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
delta_sim="${DELTA_SIM:-delta-sim}"
out="${1:-out/sweep-bash}"
# What it needs, checked before anything runs: a half-done table is worse than none.
command -v "$delta_sim" >/dev/null || { echo "sweep-bash.sh: cannot run $delta_sim (install delta-sim, see README.md, or set DELTA_SIM)" >&2; exit 2; }
command -v jq >/dev/null || { echo "sweep-bash.sh: needs jq to gather the summaries (Debian: apt-get install jq)" >&2; exit 2; }
mkdir -p "$out"

for kp in 1000 1900 3000; do
  # Exit 1 is a run that failed (its log and summary are kept): record it and go on.
  "$delta_sim" run "$here/../data/paper.json" --set controller.kp="$kp" --out "$out/kp-$kp" --quiet || [ $? -eq 1 ]
done

# One row per run: the swept value, the status and the settled error (null when undefined).
{
  echo "kp,status,settled_max_m,max_abs_torque_Nm1"
  for summary in "$out"/kp-*/summary.json; do
    jq -r '[.config.controller.kp, .status, .tracking_error_m.settled_max, .max_abs_torque_Nm[0]] | @csv' "$summary"
  done
} > "$out/table.csv"
echo "wrote $out/table.csv"
