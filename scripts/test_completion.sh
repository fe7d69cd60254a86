#!/usr/bin/env bash
# The bash completion (apps/delta-sim-completion.bash) offers the subcommands, exactly the options
# each subcommand's --help lists, the fixed values of --format, and files by kind (ctest).
#   bash scripts/test_completion.sh PATH/TO/delta-sim
set -uo pipefail
cd "$(dirname "$0")/.."
exe=$(realpath "$1")
PATH="$(dirname "$exe"):$PATH"  # the completion asks `delta-sim help keys` for the config keys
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
expect "delta-sim " "$(printf '%s\n' --help --version -h help $commands | sort -u | tr '\n' ' ' | sed 's/ $//')"
expect "delta-sim help " "$(printf '%s\n' keys $commands | sort -u | tr '\n' ' ' | sed 's/ $//')"
expect "delta-sim id" "identify"
expect "delta-sim excite data/identify-rigid.json --criterion " "cond logdet split"
for command in $commands; do
  # The options of `delta-sim COMMAND --help`: the first column of its option lines, split at commas.
  from_help=$("$exe" "$command" --help | sed -n -E 's/^  (-[^ ]+).*/\1/p' | tr ',' '\n' | sort -u | tr '\n' ' ' | sed 's/ $//')
  expect "delta-sim $command -" "$from_help"
done
expect "delta-sim plot out/paper --format " "eps pdf png svg"
expect "delta-sim plot results.csv --log " "c x xc xy xyc y yc"
expect "delta-sim run data/paper" "data/paper-literal.json data/paper-pd.json data/paper.json"
expect "delta-sim run --quiet data/paper.j" "data/paper.json"
expect "delta-sim identify tests/data/identify/rigid-v" "tests/data/identify/rigid-validate.csv"
expect "delta-sim identify tests/data/identify/tr" ""
# --set: the schema's keys, each with its `=` (here those under controller.wall), then nothing for the value.
expect "delta-sim run data/paper.json --set controller.wa" \
  "controller.wall.damping= controller.wall.normal= controller.wall.point= controller.wall.stiffness= controller.wall="
expect "delta-sim run data/paper.json --set controller.kp=" ""
[ "$("$exe" help keys | wc -l)" -gt 80 ] || { echo "test_completion: delta-sim help keys lists too few keys" >&2; failures=$((failures + 1)); }
# Numbers complete as nothing, not as file names.
for option in "workspace data/paper.json --step" "workspace data/paper.json --low" "workspace data/paper.json --joint-range" \
              "identify x.csv --from" "sweep s.json --jobs" "excite data/paper.json --period"; do
  expect "delta-sim $option " ""
done

[ "$failures" -eq 0 ] || exit 1
echo "test_completion: subcommands, options (as --help lists them), values and files complete"
