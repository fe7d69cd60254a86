#!/usr/bin/env bash
# The MuJoCo plant's accuracy against its speed (docs/mujoco.md): the paper scenario
# (5 s, computed torque) on the MuJoCo plant for several steps and constraint time constants,
# compared with the rigid-body plant integrated by RKF78 at 1e-12 (the reference) and with the
# rigid plant's default RK4: max joint-angle difference over the run, MuJoCo's largest loop-closure
# error, settled tracking error and wall time (median of 3).
#   scripts/mujoco_accuracy.sh [DELTA_SIM]     (default build/release/apps/delta-sim)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
delta_sim="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
paper="$root/data/paper.json"
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

# max |theta_A - theta_B| over two logs of the same ticks (columns 2-4)
angle_difference() {
  paste -d, "$1" "$2" | awk -F, 'NR > 1 { for (i = 2; i <= 4; i++) { d = $i - $(i + 22); if (d < 0) d = -d; if (d > m) m = d } }
                                 END { printf "%.2g", m }'
}
# median wall time of 3 runs; the last run's folder is $work/$name
timed_run() {
  local name="$1"; shift
  for k in 1 2 3; do
    rm -rf "$work/$name"
    local start=$(date +%s.%N)
    "$delta_sim" run "$paper" -q --out "$work/$name" "$@" || true
    awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f\n", b - a }'
  done | sort -n | sed -n 2p
}
field() { grep -o "\"$2\": [0-9.e+-]*" "$work/$1/summary.json" | head -1 | awk '{ print $2 }'; }

timed_run reference --set plant.integrator.method=rkf78 --set plant.integrator.abs_tol=1e-12 --set plant.integrator.rel_tol=1e-12 > /dev/null
rigid_wall=$(timed_run rigid)
echo
echo "| plant | step [s] | solref time constant [s] | integrator | max abs(theta - theta_ref) [rad] | vs rigid RK4 [rad] | loop-closure error [m] | settled max [mm] | wall [s] |"
echo "|---|---|---|---|---|---|---|---|---|"
printf "| rigid (default) | 1e-3 | - | rk4 | %s | 0 | - | %.4f | %s |\n" "$(angle_difference "$work/rigid/log.csv" "$work/reference/log.csv")" \
  "$(awk -v x="$(field rigid settled_max)" 'BEGIN { print 1e3 * x }')" "$rigid_wall"
while read -r step timeconst integrator; do
  wall=$(timed_run mujoco --set plant.model=mujoco --set plant.mujoco.timestep="$step" \
    --set "plant.mujoco.solref=[$timeconst,1]" --set plant.mujoco.integrator="$integrator")
  printf "| mujoco | %s | %s | %s | %s | %s | %.2g | %.4f | %s |\n" "$step" "$timeconst" "$integrator" \
    "$(angle_difference "$work/mujoco/log.csv" "$work/reference/log.csv")" \
    "$(angle_difference "$work/mujoco/log.csv" "$work/rigid/log.csv")" \
    "$(field mujoco constraint_violation_m)" "$(awk -v x="$(field mujoco settled_max)" 'BEGIN { print 1e3 * x }')" "$wall"
done <<'GRID'
1e-4 0.02 RK4
1e-4 0.002 RK4
1e-4 0.0005 RK4
1e-4 0.0002 RK4
2e-4 0.002 RK4
2e-4 0.0004 RK4
5e-4 0.001 RK4
1e-4 0.0002 Euler
5e-5 0.0001 Euler
GRID
echo
echo "machine: load average $(cut -d' ' -f1-3 /proc/loadavg) after"
