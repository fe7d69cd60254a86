#!/usr/bin/env bash
# Submit a sweep to Slurm as a job array of TASKS shards, and a merge that runs after all of them.
#   examples/slurm-submit.sh SWEEP.json OUT [TASKS]      (default TASKS: 4)
# Prints the two job ids. When the merge job is done, OUT/results.csv holds one row per point.
# DELTA_SIM names the executable (exported to the jobs with the rest of the environment).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
sweep="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
mkdir -p "$2"
out="$(cd "$2" && pwd)"
tasks="${3:-4}"
array=$(sbatch --parsable --array="0-$((tasks - 1))" --chdir="$out" "$here/slurm-array.sbatch" "$sweep" "$out")
merge=$(sbatch --parsable --dependency="afterok:$array" --chdir="$out" "$here/slurm-merge.sbatch" "$out")
echo "array job $array ($tasks tasks), merge job $merge"
