#!/usr/bin/env bash
# Builds the libFuzzer harnesses (CMake preset `fuzz`: clang, ASan + UBSan) and runs each for
# SECONDS (default 600), all at once, from the committed seed corpus in tests/fuzz/corpus/.
# New inputs go to build/fuzz/corpus-*/, crashes to build/fuzz/artifacts/. Prints the number
# of executions of each; exits non-zero if a harness found a crash or a sanitizer report.
#   bash scripts/fuzz.sh [SECONDS] [config|csv|numbers|writers|recording]
set -uo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
only=${2:-}
cmake --preset fuzz >/dev/null && cmake --build build/fuzz -j2 >/dev/null || exit 2
mkdir -p build/fuzz/artifacts
pids=()
for name in config csv numbers writers recording; do
  [[ -n "$only" && "$only" != "$name" ]] && continue
  mkdir -p "build/fuzz/corpus-$name"
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "build/fuzz/tests/fuzz/fuzz_$name" "build/fuzz/corpus-$name" "tests/fuzz/corpus/$name" \
    -max_total_time="$seconds" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="build/fuzz/artifacts/$name-" -print_final_stats=1 \
    > "build/fuzz/fuzz_$name.log" 2>&1 &
  pids+=("$!:$name")
done
status=0
for entry in "${pids[@]}"; do
  pid=${entry%%:*}
  name=${entry#*:}
  if wait "$pid"; then result=ok; else result=FAILED; status=1; fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build/fuzz/fuzz_$name.log" | grep -o '[0-9]*$')
  echo "fuzz_$name: $result, ${runs:-?} executions in $seconds s (log: build/fuzz/fuzz_$name.log)"
done
exit $status
