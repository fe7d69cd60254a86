#!/usr/bin/env bash
# `cmake --install BUILD --prefix P` gives a working program with its man page and bash completion,
# the schemas, the docs, and the library with its headers and package config: a project outside
# (tests/consumer) finds it with find_package(delta_sim), builds against it and runs (ctest).
#   bash scripts/test_install.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
for file in bin/delta-sim share/man/man1/delta-sim.1 share/bash-completion/completions/delta-sim \
            share/delta-sim/schemas/config.schema.json share/delta-sim/schemas/summary.schema.json \
            share/delta-sim/schemas/identify-report.schema.json share/delta-sim/schemas/sweep.schema.json \
            share/doc/delta-sim/README.md share/doc/delta-sim/model.md share/doc/delta-sim/formats.md \
            share/doc/delta-sim/identification.md share/doc/delta-sim/plotting.md \
            lib/libdelta_sim.a include/delta/loop/simulation.hpp include/delta/version.hpp \
            lib/cmake/delta_sim/delta_simConfig.cmake lib/cmake/delta_sim/delta_simConfigVersion.cmake; do
  [ -f "$prefix/$file" ] || { echo "test_install: $file not installed" >&2; exit 1; }
done
"$prefix/bin/delta-sim" --version | grep -q '^delta-sim ' || { echo "test_install: the installed program does not run" >&2; exit 1; }
"$prefix/bin/delta-sim" validate data/paper.json >/dev/null
# The man page reads as one (every subcommand has its section).
for command in run identify validate export-mjcf excite workspace sweep plot; do
  grep -q "^\.SS $command\$" "$prefix/share/man/man1/delta-sim.1" ||
    { echo "test_install: the man page has no section for $command" >&2; exit 1; }
done

# A project outside the tree, built against the installed package only.
cmake -S tests/consumer -B "$prefix/consumer-build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$prefix/consumer-build" >/dev/null
"$prefix/consumer-build/consumer" data/paper.json
echo "test_install: program, man page, completion, schemas, docs and library installed under a prefix; the program runs and a consumer project builds against the package"
