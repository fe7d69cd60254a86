#!/usr/bin/env bash
# `cmake --install BUILD --prefix P` gives a working program, the schemas and the docs (ctest).
#   bash scripts/test_install.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
for file in bin/delta-sim share/delta-sim/schemas/config.schema.json share/delta-sim/schemas/summary.schema.json \
            share/delta-sim/schemas/identify-report.schema.json share/delta-sim/schemas/sweep.schema.json \
            share/doc/delta-sim/README.md share/doc/delta-sim/model.md share/doc/delta-sim/formats.md \
            share/doc/delta-sim/identification.md share/doc/delta-sim/plotting.md; do
  [ -f "$prefix/$file" ] || { echo "test_install: $file not installed" >&2; exit 1; }
done
"$prefix/bin/delta-sim" --version | grep -q '^delta-sim ' || { echo "test_install: the installed program does not run" >&2; exit 1; }
"$prefix/bin/delta-sim" validate data/paper.json >/dev/null
echo "test_install: program, schemas and docs installed under a prefix, and the program runs"
