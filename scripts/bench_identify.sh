#!/usr/bin/env bash
# Command-line timing of `delta-sim identify` on a 100,000-sample log (reading the 43 MB CSV
# included), with hyperfine. Run from the repository root after a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
exe=build/release/apps/delta-sim
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$exe" run data/identify-rigid.json --set duration=99.999 --out "$work/log" --quiet
wc -l "$work/log/log.csv"
hyperfine --warmup 1 --runs 5 \
  "$exe identify $work/log/log.csv --config data/identify-rigid.json --out $work/report.json -q" \
  "$exe identify $work/log/log.csv --config data/identify-rigid.json --friction --out $work/report.json -q" \
  "$exe identify $work/log/log.csv --config data/identify-rigid.json --estimate-derivatives --out $work/report.json -q"
