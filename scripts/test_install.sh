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
            share/delta-sim/schemas/recording.schema.json \
            share/doc/delta-sim/README.md share/doc/delta-sim/LICENSE share/doc/delta-sim/CITATION.cff \
            share/doc/delta-sim/docs/usage.md share/doc/delta-sim/docs/model.md share/doc/delta-sim/docs/formats.md \
            share/delta-sim/data/paper.json share/delta-sim/data/wall.json share/delta-sim/examples/kp-sweep.json \
            lib/libdelta_sim.a include/delta/loop/simulation.hpp include/delta/version.hpp \
            lib/cmake/delta_sim/delta_simConfig.cmake lib/cmake/delta_sim/delta_simConfigVersion.cmake; do
  [ -f "$prefix/$file" ] || { echo "test_install: $file not installed" >&2; exit 1; }
done
"$prefix/bin/delta-sim" --version | grep -q '^delta-sim ' || { echo "test_install: the installed program does not run" >&2; exit 1; }
"$prefix/bin/delta-sim" validate data/paper.json >/dev/null
# The installed examples run where they are installed (their schema and base paths are relative).
"$prefix/bin/delta-sim" validate "$prefix/share/delta-sim/data/paper.json" >/dev/null
"$prefix/bin/delta-sim" sweep "$prefix/share/delta-sim/examples/kp-sweep.json" -q --out "$prefix/kp" >/dev/null
[ -x "$prefix/share/delta-sim/examples/sweep-bash.sh" ] || { echo "test_install: examples/sweep-bash.sh lost its x bit" >&2; exit 1; }
# Every relative link of the installed README and docs reaches an installed file (links into the
# source tree, ../src/ and ../tests/, are not installed and are skipped).
doc=$prefix/share/doc/delta-sim
for page in "$doc/README.md" "$doc"/docs/*.md; do
  for target in $(grep -o '](\([^)#:]*\)' "$page" | sed 's/^](//' | grep -v -E '^(\.\./)?(src|tests|apps|scripts|bench)/' | sort -u); do
    [ -e "$(dirname "$page")/$target" ] || { echo "test_install: ${page#$prefix/}: link $target is broken where installed" >&2; exit 1; }
  done
done
# The man page names the installed files, every doc among them.
man_page=$prefix/share/man/man1/delta-sim.1
for name in usage.md workspace.md haptics.md studies.md data/ examples/; do
  grep -q "$name" "$man_page" || { echo "test_install: the man page does not mention $name" >&2; exit 1; }
done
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
