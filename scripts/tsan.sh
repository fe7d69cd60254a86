#!/usr/bin/env bash
# Builds the tests with ThreadSanitizer (CMake preset `tsan`) and runs the ones that start threads:
# parallel_for itself, the sweep (its workers, its monitor, resume, shards and merge), transparency
# (probes on every core), workspace maps, and the signals that stop them. Exits non-zero on a race
# report or a failed test. By hand (not in CI: the build takes about 10 minutes on 2 cores):
#   bash scripts/tsan.sh [GTEST_FILTER]
set -euo pipefail
cd "$(dirname "$0")/.."
filter=${1:-'ParallelFor.*:Sweep*:Transparency*:Workspace*:Integrity*:Newcomer.*Jobs*:Excite*'}
cmake --preset tsan -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 >/dev/null
cmake --build --preset tsan -j "$(nproc 2>/dev/null || echo 2)" --target delta_sim_tests delta-sim
# halt_on_error: the first race fails the run, with both stacks; second_deadlock_stack for lock orders.
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}" \
  ./build/tsan/tests/delta_sim_tests --gtest_filter="$filter" --gtest_brief=1
