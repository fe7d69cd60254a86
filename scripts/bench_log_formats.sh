#!/usr/bin/env bash
# Size and speed of the log's formats (output.format, output.precision) on the paper's scenario
# run for 60 s (60,001 rows): the file's size, the time of `run` writing it, and the time of
# `identify` reading it, side by side with hyperfine. Run from the repository root after a
# release build; the figures are in docs/formats.md (log size).
set -euo pipefail
cd "$(dirname "$0")/.."
exe=build/release/apps/delta-sim
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
formats=("csv" "csv.gz")
precisions=("" 6)
names=()
for format in "${formats[@]}"; do
  for precision in "${precisions[@]}"; do
    name="$format${precision:+-p$precision}"
    settings="--set duration=60 --set output.format=$format${precision:+ --set output.precision=$precision}"
    names+=("$name")
    echo "$settings" > "$work/$name.settings"
    "$exe" run data/paper.json $settings --out "$work/$name" --quiet
  done
done
printf '%-12s %12s %10s\n' format bytes bytes/row
for name in "${names[@]}"; do
  log=$(ls "$work/$name"/log.csv*)
  bytes=$(stat -c %s "$log")
  printf '%-12s %12d %10.1f\n' "$name" "$bytes" "$(echo "$bytes / 60001" | bc -l)"
done
write=()
read=()
for name in "${names[@]}"; do
  write+=(-n "run $name" "$exe run data/paper.json $(cat "$work/$name.settings") --out $work/w-$name --quiet")
  read+=(-n "identify $name" "$exe identify $(ls "$work/$name"/log.csv*) --from 1 --out $work/$name.json -q")
done
hyperfine --warmup 1 --runs 7 --export-json "$work/write.json" "${write[@]}" >/dev/null
hyperfine --warmup 1 --runs 7 --export-json "$work/read.json" "${read[@]}" >/dev/null
echo "medians of 7 (s), and each against the first:"
jq -r '.results as $r | $r[] | "\(.command)\t\(.median * 1000 | round / 1000)\t\(.median / $r[0].median * 100 | round / 100)x"' \
  "$work/write.json" "$work/read.json" | column -t -s $'\t'
