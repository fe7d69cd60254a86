#!/usr/bin/env bash
# The bash completion (apps/delta-sim-completion.bash) offers the subcommands, exactly the options
# each subcommand's --help lists, the fixed values of --format, and files by kind (ctest).
#   bash scripts/test_completion.sh PATH/TO/delta-sim
set -uo pipefail
cd "$(dirname "$0")/.."
exe=$1
source apps/delta-sim-completion.bash
failures=0

# What completing LINE offers (LINE ending in a space completes a new, empty word), sorted, one line.
offered() {
  read -r -a COMP_WORDS <<<"$1"
  [[ $1 == *" " ]] && COMP_WORDS+=("")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  COMPREPLY=()
  _delta_sim
  printf '%s\n' "${COMPREPLY[@]}" | sort -u | tr '\n' ' ' | sed 's/ $//'
}
expect() {  # LINE EXPECTED
  local got
  got=$(offered "$1")
  if [ "$got" != "$2" ]; then
    echo "test_completion: '$1<TAB>' offers '$got', expected '$2'" >&2
    failures=$((failures + 1))
  fi
}

# The subcommands `delta-sim --help` lists: a new one must be added to the completion.
commands=$("$exe" --help | sed -n '/^Subcommands:/,$p' | sed -n -E 's/^  ([a-z][a-z-]*) .*/\1/p')
expect "delta-sim " "$(printf '%s\n' --help --version -h $commands | sort -u | tr '\n' ' ' | sed 's/ $//')"
expect "delta-sim id" "identify"
expect "delta-sim excite data/identify-rigid.json --criterion " "cond logdet split"
for command in $commands; do
  # The options of `delta-sim COMMAND --help`: the first column of its option lines, split at commas.
  from_help=$("$exe" "$command" --help | sed -n -E 's/^  (-[^ ]+).*/\1/p' | tr ',' '\n' | sort -u | tr '\n' ' ' | sed 's/ $//')
  expect "delta-sim $command -" "$from_help"
done
expect "delta-sim plot out/paper --format " "pdf png svg"
expect "delta-sim plot results.csv --log " "x xy y"
expect "delta-sim run data/paper" "data/paper-literal.json data/paper-pd.json data/paper.json"
expect "delta-sim run --quiet data/paper.j" "data/paper.json"
expect "delta-sim identify tests/data/identify/rigid-v" "tests/data/identify/rigid-validate.csv"
expect "delta-sim identify tests/data/identify/tr" ""
expect "delta-sim run data/paper.json --set " ""

[ "$failures" -eq 0 ] || exit 1
echo "test_completion: subcommands, options (as --help lists them), values and files complete"
