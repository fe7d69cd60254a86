#!/usr/bin/env bash
# After every array task: gather the shards' results into OUT/results.csv.
#   sbatch --dependency=afterok:JOBID examples/slurm-merge.sbatch OUT
#SBATCH --job-name=delta-merge
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail
out="$1"
delta_sim="${DELTA_SIM:-delta-sim}"
"$delta_sim" sweep --merge "$out"/shard-* --out "$out"
