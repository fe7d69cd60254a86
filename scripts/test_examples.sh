#!/usr/bin/env bash
# Exercises examples/sweep-bash.sh and examples/sweep-parallel.sh (locally and through
# parallel's --sshlogin form with the local host ":") and checks the tables they gather.
#   scripts/test_examples.sh [DELTA_SIM]   (default build/release/apps/delta-sim)
# Exit 0 on success, 77 (skipped) when jq or GNU parallel is missing, 1 on a failed check.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export DELTA_SIM="$(realpath "${1:-$root/build/release/apps/delta-sim}")"
for tool in jq parallel; do
  command -v "$tool" >/dev/null || { echo "test_examples: $tool is missing (apt-get install $tool): skipped"; exit 77; }
done
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"

fail() { echo "test_examples: FAILED: $*" >&2; exit 1; }

# The expected table: kp, status ok, a settled error under the paper's 3 mm.
check_table() {
  local table="$1"
  [ -f "$table" ] || fail "$table missing"
  [ "$(head -1 "$table")" = "kp,status,settled_max_m,max_abs_torque_Nm1" ] || fail "$table: header $(head -1 "$table")"
  [ "$(tail -n +2 "$table" | wc -l)" -eq 3 ] || fail "$table: expected 3 rows, got $(tail -n +2 "$table" | wc -l)"
  [ "$(cut -d, -f1 "$table" | tail -n +2 | sort -n | tr '\n' ' ')" = "1000 1900 3000 " ] || fail "$table: kp column"
  tail -n +2 "$table" | awk -F, '$2 != "\"ok\"" || $3 <= 0 || $3 >= 0.003 { bad = 1 } END { exit bad }' ||
    fail "$table: a run not ok or a settled error outside (0, 3 mm): $(cat "$table")"
  echo "test_examples: $table ok"
}

bash "$root/examples/sweep-bash.sh" bash-out >/dev/null
check_table bash-out/table.csv
bash "$root/examples/sweep-parallel.sh" parallel-out >/dev/null
check_table parallel-out/table.csv
bash "$root/examples/sweep-parallel.sh" ssh-out : >/dev/null
check_table ssh-out/table.csv
[ "$(tail -n +2 ssh-out/joblog.tsv | wc -l)" -eq 3 ] || fail "the --sshlogin run's job log has not 3 jobs"
# Without jq (a PATH with only what the scripts call before their check) each says so and exits 2,
# leaving no half-written table.
mkdir nojq && ln -s "$(command -v dirname)" nojq/dirname
for script in sweep-bash.sh sweep-parallel.sh; do
  status=0
  PATH="$work/nojq" /bin/bash "$root/examples/$script" "nojq-$script" 2>nojq.err >/dev/null || status=$?
  [ "$status" -eq 2 ] || fail "$script without jq: exit $status, expected 2"
  grep -q -E "needs (jq|GNU parallel)" nojq.err || fail "$script without jq: $(cat nojq.err)"
  [ ! -e "nojq-$script/table.csv" ] || fail "$script without jq wrote a table"
done
# The same values give the same numbers whichever way they ran.
cmp <(cut -d, -f1-3 bash-out/table.csv) <(cut -d, -f1-3 parallel-out/table.csv) || fail "bash and parallel tables differ"
echo "test_examples: 4 passed, 0 failed"
