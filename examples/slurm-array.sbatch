#!/usr/bin/env bash
# One task of a Slurm job array: shard K of N of a sweep, into its own folder.
# Submit with examples/slurm-submit.sh (which also queues the merge), or by hand:
#   sbatch --array=0-3 examples/slurm-array.sbatch SWEEP.json OUT
#SBATCH --job-name=delta-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
sweep="$1"
out="$2"
delta_sim="${DELTA_SIM:-delta-sim}"
shard="${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"
# Every task checks and runs only its own points (i mod N = K), with the CPUs Slurm gave it.
"$delta_sim" sweep "$sweep" --shard "$shard" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$out/shard-${SLURM_ARRAY_TASK_ID}" --quiet
