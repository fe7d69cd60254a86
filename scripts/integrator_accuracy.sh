#!/usr/bin/env bash
# Integrator accuracy on a config (default data/paper.json): each method against a tight
# RKF78 reference (abs = rel = 1e-14); prints the largest joint-angle and platform deviations.
#   scripts/integrator_accuracy.sh [CONFIG]
set -euo pipefail
cd "$(dirname "$0")/.."
config="${1:-data/paper.json}"
exe=build/release/apps/delta-sim
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$exe" run "$config" -q --out "$work/reference" --set 'plant.integrator.method="rkf78"' \
  --set plant.integrator.abs_tol=1e-14 --set plant.integrator.rel_tol=1e-14
"$exe" run "$config" -q --out "$work/rk4" --set 'plant.integrator.method="rk4"'
"$exe" run "$config" -q --out "$work/dopri5" --set 'plant.integrator.method="dopri5"'
python3 - "$work" <<'PY'
import csv, sys
work = sys.argv[1]
def load(name):
    return list(csv.DictReader(open(f"{work}/{name}/log.csv")))
reference = load("reference")
for name in ("rk4", "dopri5"):
    rows = load(name)
    dtheta = max(abs(float(a[f"theta{i}"]) - float(b[f"theta{i}"])) for a, b in zip(reference, rows) for i in (1, 2, 3))
    dp = max(abs(float(a[k]) - float(b[k])) for a, b in zip(reference, rows) for k in "xyz")
    print(f"{name:7s} max |theta - theta_ref| = {dtheta:.2e} rad, max |P - P_ref| = {dp:.2e} m")
PY
