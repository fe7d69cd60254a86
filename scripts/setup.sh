#!/usr/bin/env bash
# One-command set-up on Debian 12 (as root): install what is missing, build, then
#   scripts/setup.sh run    run the shipped example: delta-sim run data/paper.json, and draw its
#                           figures (delta-sim plot out/paper)
#   scripts/setup.sh test   run the whole test suite (what CI runs): the release build's tests,
#                           then the same tests built with AddressSanitizer + UBSan (preset asan)
#   scripts/setup.sh build  install and build everything test builds (tests, benchmarks), run nothing
set -euo pipefail
cd "$(dirname "$0")/.."

mode="${1:-run}"
case "$mode" in run|test|build) ;; *) echo "usage: scripts/setup.sh [run|test|build]" >&2; exit 2 ;; esac

# What running needs: the compiler, the libraries, gnuplot for `delta-sim plot`, help2man for the
# man page the install puts beside the program.
packages=(build-essential cmake ninja-build g++ pkg-config
          libeigen3-dev libceres-dev libcli11-dev nlohmann-json3-dev libboost-dev
          libvalijson-dev zlib1g-dev libmujoco-dev libnlopt-dev
          gnuplot-nox fonts-dejavu-core fonts-lmodern help2man)
# What testing adds: GoogleTest, Google Benchmark, clang (sanitizers, libFuzzer: scripts/fuzz.sh),
# the measurement and example tools (scripts/bench_*.sh, examples/ and their tests), python3
# (scripts/mutants.sh, scripts/integrator_accuracy.sh).
if [ "$mode" != run ]; then
  packages+=(libgtest-dev libbenchmark-dev clang libclang-rt-14-dev hyperfine time
             jq parallel slurm-wlm munge python3)
fi

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

jobs="$(nproc 2>/dev/null || echo 2)"
# The presets build with Ninja: it compiles the tests while the library is still being compiled
# (make waits for each library first), which takes a fifth off a clean build on 2 cores. A build
# folder configured earlier with make is configured afresh.
for folder in build/release build/asan; do
  if [ -f "$folder/CMakeCache.txt" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$folder/CMakeCache.txt"; then
    echo "setup: $folder was configured for another generator; configuring it afresh for Ninja"
    rm -rf "$folder"
  fi
done
# One compiler process per 8 sources (a unity build): each heavy header (Eigen, Ceres, nlohmann_json,
# GoogleTest) is parsed and its templates instantiated once per 8 files, not once per file. A clean
# build takes 40 % less CPU; an edit recompiles its 8-file batch (build without it for edit-compile work).
unity=(-DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8)
if [ "$mode" != run ]; then
  cmake --preset release "${unity[@]}" -DDELTA_BUILD_TESTS=ON -DDELTA_BUILD_BENCHMARKS=ON >/dev/null
  cmake --build --preset release -j "$jobs"
else
  # Only the library and the program: the tests and benchmarks belong to `test`.
  cmake --preset release "${unity[@]}" -DDELTA_BUILD_TESTS=OFF -DDELTA_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build --preset release -j "$jobs" --target delta-sim delta-sim-manpage
fi

case "$mode" in
  run)   # On PATH, so the README's `delta-sim run ...` works as typed (as root: /usr/local/bin).
         if [ "$(id -u)" -eq 0 ]; then
           cmake --install build/release --prefix /usr/local >/dev/null
           echo "setup: installed $(command -v delta-sim || echo /usr/local/bin/delta-sim)"
         else
           echo "setup: not root, so not installed: add $PWD/build/release/apps to PATH"
         fi
         ./build/release/apps/delta-sim run data/paper.json
         ./build/release/apps/delta-sim plot out/paper ;;
  test)  ctest --preset release -j "$jobs"
         cmake --preset asan "${unity[@]}" >/dev/null
         cmake --build --preset asan -j "$jobs"
         # The example scripts (Examples.*) and the packaging (Install.*) ran above; the examples'
         # code paths are the Sweep.* tests here. The coverage study (Coverage.*: 8000 fits, a
         # statistical check) ran above too; identify's code paths are the Identify.* tests here.
         # So did the transparency targets at 10 kHz (TransparencyTargets.*, 30 s here); their
         # code paths are the Transparency.* tests here. And the killed results-only sweep (eight
         # 300 s runs, 26 s here): its signal path is Sweep.AnInterruptedSweep... here, its rows
         # the other SweepResultsOnly.* tests. Two more ran above that repeat under ASan what others
         # test here: 18 wall runs at 20 substeps (Hardening.AVibratingHandle..., 45 s here; the
         # between-ticks singularity check is Hardening.* and Simulation.* here) and identify's heap
         # at 10^6 samples (Allocation.IdentifyMemory..., 32 s here; a heap count, which ASan's own
         # allocator distorts; identify's streaming is the Identify.* tests here).
         ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
           ctest --preset asan -j "$jobs" \
             -E '^(Examples|Install|Coverage|TransparencyTargets)[.]|^SweepResultsOnly[.]AKilled|^Hardening[.]AVibratingHandle|^Allocation[.]IdentifyMemory' ;;
  build) ;;
esac
