#!/usr/bin/env bash
# One-command set-up on Debian 12 (as root): install what is missing, build, then
#   scripts/setup.sh run    run the shipped example: delta-sim run data/paper.json
#   scripts/setup.sh test   run the whole test suite (what CI runs)
#   scripts/setup.sh build  just build
set -euo pipefail
cd "$(dirname "$0")/.."

mode="${1:-run}"
packages=(build-essential cmake g++ pkg-config
          libeigen3-dev libceres-dev libcli11-dev nlohmann-json3-dev libboost-dev libgtest-dev
          libbenchmark-dev libvalijson-dev)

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
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"

case "$mode" in
  run)   ./build/release/apps/delta-sim run data/paper.json ;;
  test)  ctest --preset release -j "$jobs" ;;
  build) ;;
  *) echo "usage: scripts/setup.sh [run|test|build]" >&2; exit 2 ;;
esac
