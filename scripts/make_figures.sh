#!/usr/bin/env bash
# Regenerates the figures in docs/figures/ (shown in the README and docs/) from the shipped configs, after a
# release build (scripts/setup.sh build), from the repository root or anywhere:
#   - the paper's Figs. 4-8 for data/paper.json (computed torque);
#   - its Cartesian errors beside data/paper-pd.json's (plain PD), overlaid;
#   - the identification of data/identify-rigid.json's log, validated on identify-rigid-validate's:
#     torque residuals of the five models and the rod-split estimates;
#   - a workspace map of the paper's geometry with 2 N*m motors, the plane x = 0.2 m, joints within
#     -45..90 degrees.
# The runs go to out/figures/ (kept, so the figures' notes name files that exist).
set -euo pipefail
cd "$(dirname "$0")/.."
exe=build/release/apps/delta-sim
[ -x "$exe" ] || { echo "make_figures: $exe not built (run scripts/setup.sh build)" >&2; exit 2; }
work=out/figures
figures=docs/figures
size=900x675
mkdir -p "$figures"

"$exe" run data/paper.json --out "$work/paper" --quiet
"$exe" run data/paper-pd.json --out "$work/paper-pd" --quiet
"$exe" plot "$work/paper" --size "$size" --out "$work/paper-figures" --quiet
"$exe" plot "$work/paper" "$work/paper-pd" --size "$size" --out "$work/compare" --quiet
for figure in fig4-x-tracking fig5-yz-path fig6-cartesian-errors fig7-joint-angles fig8-joint-torques; do
  cp "$work/paper-figures/$figure.png" "$figures/paper-$figure.png"
done
cp "$work/compare/fig6-cartesian-errors.png" "$figures/paper-vs-pd-cartesian-errors.png"

"$exe" run data/identify-rigid.json --out "$work/identify-rigid" --quiet
"$exe" run data/identify-rigid-validate.json --out "$work/identify-rigid-validate" --quiet
"$exe" identify "$work/identify-rigid/log.csv" --config data/identify-rigid.json \
  --validate "$work/identify-rigid-validate/log.csv" --out "$work/identify-rigid/identify-rigid-report.json" --quiet
"$exe" plot "$work/identify-rigid/identify-rigid-report.json" --size "$size" --out "$work/identify-figures" --quiet
cp "$work/identify-figures/identify-residuals.png" "$figures/identify-rigid-residuals.png"
cp "$work/identify-figures/identify-split.png" "$figures/identify-rigid-split.png"
"$exe" workspace data/paper.json --set plant.actuator.torque_limit=2 --slice x=0.2 --grid 81 --joint-range -45,90 \
  --force 12 --out "$work/workspace" --quiet
"$exe" plot "$work/workspace/workspace.csv" --out "$work/workspace" --quiet
cp "$work/workspace/workspace-x-slice.png" "$figures/workspace-x-slice.png"
ls -l "$figures"
