#!/usr/bin/env bash
# Command-line timing and peak memory of `delta-sim identify` (reading the CSV included), on logs
# of the rigid plant under data/identify-rigid.json's excitation, all 61 columns:
#   10^5 samples (43 MB): hyperfine, least squares, --friction, --estimate-derivatives;
#   10^6 samples (427 MB) and one hour at 1 kHz (3.6 x 10^6 samples, 1.5 GB): wall time and peak
#   resident memory from /usr/bin/time -v.
# Run from the repository root after a release build (needs hyperfine and python3). BASELINE=/path/to/an/older/delta-sim runs
# that one beside it (same logs, same machine, one after the other); SIZES="1e5 1e6" skips the
# hour-long log (it needs 2 GB of disk in $TMPDIR and a few minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
exe=build/release/apps/delta-sim
baseline=${BASELINE:-}
sizes=${SIZES:-1e5 1e6 1h}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -m1 "model name" /proc/cpuinfo
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
config=data/identify-rigid.json
for size in $sizes; do
  case $size in
    1e5) duration=99.999 ;;
    1e6) duration=999.999 ;;
    1h) duration=3599.999 ;;
    *) echo "unknown size $size (1e5, 1e6 or 1h)" >&2; exit 2 ;;
  esac
  "$exe" run $config --set duration=$duration --out "$work/$size" --quiet
  log="$work/$size/log.csv"
  echo "== $size: $(($(wc -l < "$log") - 1)) samples, $(du -m "$log" | cut -f1) MB"
  if [[ $size == 1e5 ]]; then
    commands=()
    for binary in $baseline $exe; do
      for options in "" "--friction" "--estimate-derivatives"; do
        commands+=("$binary identify $log --config $config $options --out $work/report.json -q")
      done
    done
    hyperfine -N --warmup 1 --runs 10 --export-json "$work/hyperfine.json" "${commands[@]}" > /dev/null
    python3 -c 'import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    print("median %6.1f ms (min %6.1f, max %6.1f)  %s" % (1e3 * r["median"], 1e3 * r["min"], 1e3 * r["max"], r["command"]))' "$work/hyperfine.json"
  fi
  for binary in $baseline $exe; do
    /usr/bin/time -v "$binary" identify "$log" --config $config --out "$work/report.json" -q 2> "$work/time.txt"
    wall=$(grep "Elapsed (wall clock)" "$work/time.txt" | awk '{print $NF}')
    rss=$(grep "Maximum resident set size" "$work/time.txt" | awk '{print $NF}')
    echo "$binary: wall $wall, peak resident $((rss / 1024)) MB"
  done
  rm -rf "${work:?}/$size"
done
