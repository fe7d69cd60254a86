#!/usr/bin/env bash
# Regenerates the golden identification logs in tests/data/identify/ from the data/identify-*.json
# configs (run from the repository root after a release build). The logs are committed: the
# identify tests read them as they are, so a change to the simulator does not move the goldens.
# Their true parameters are in tests/data/identify/truth.json (see the README there).
set -euo pipefail
cd "$(dirname "$0")/.."
exe=build/release/apps/delta-sim
out=tests/data/identify
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
for name in rigid rigid-validate lumped-0.60 lumped-paper still; do
  "$exe" run "data/identify-$name.json" --out "$work/$name" --quiet
  cp "$work/$name/log.csv" "$out/$name.csv"
done
# The rigid log as an encoder log would be: only t, theta1..3, tau1..3 (columns 1-4, 11-13).
cut -d, -f1-4,11-13 "$out/rigid.csv" > "$out/rigid-no-derivatives.csv"
ls -l "$out"
