#!/usr/bin/env bash
# The same sweep with GNU parallel (Debian package `parallel`): the runs spread over the cores, or
# over several hosts with --sshlogin (each host needs delta-sim and the config at the same path,
# and a shared or gathered output folder).
#   examples/sweep-parallel.sh [OUT] [SSHLOGINS]
#     SSHLOGINS: parallel's --sshlogin list, e.g. ":" (this host), "4/alice@node1,4/alice@node2"
# DELTA_SIM names the executable (default: delta-sim on PATH).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
delta_sim="${DELTA_SIM:-delta-sim}"
# What it needs, checked before anything runs: a half-done table is worse than none.
command -v "$delta_sim" >/dev/null || { echo "sweep-parallel.sh: cannot run $delta_sim (install delta-sim, see README.md, or set DELTA_SIM)" >&2; exit 2; }
command -v parallel >/dev/null || { echo "sweep-parallel.sh: needs GNU parallel (Debian: apt-get install parallel)" >&2; exit 2; }
command -v jq >/dev/null || { echo "sweep-parallel.sh: needs jq to gather the summaries (Debian: apt-get install jq)" >&2; exit 2; }
out="$(mkdir -p "${1:-out/sweep-parallel}" && cd "${1:-out/sweep-parallel}" && pwd)"
config="$here/../data/paper.json"
hosts=()
[ -n "${2:-}" ] && hosts=(--sshlogin "$2")

# One job per value; {} is the value. --halt never: a failed run (exit 1) does not stop the others.
parallel "${hosts[@]}" --halt never --joblog "$out/joblog.tsv" \
  "$delta_sim" run "$config" --set controller.kp={} --out "$out/kp-{}" --quiet \
  ::: 1000 1900 3000 || true

{
  echo "kp,status,settled_max_m,max_abs_torque_Nm1"
  for summary in "$out"/kp-*/summary.json; do
    jq -r '[.config.controller.kp, .status, .tracking_error_m.settled_max, .max_abs_torque_Nm[0]] | @csv' "$summary"
  done
} > "$out/table.csv"
echo "wrote $out/table.csv"
