#!/usr/bin/env bash
# One experiment as a Slurm job array: task K of N runs shard K/N into its own folder; merge
# the shards afterwards with `sortie report out/<name>/shard-*`.
#
#   sbatch --array=0-7 deploy/slurm/sortie-batch.sbatch scenarios/experiments/engine_smoke.ron out/smoke
#
# Shard assignment is by run index (run i belongs to shard i mod N), so it does not depend on
# when or where the tasks run; a task that was killed is re-run with the same command (it
# resumes, skipping the runs its results.jsonl already holds).
#SBATCH --job-name=sortie
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=sortie-%A_%a.log
set -euo pipefail

EXPERIMENT=${1:?usage: sbatch --array=0-(N-1) sortie-batch.sbatch EXPERIMENT.ron OUT_DIR}
OUT=${2:?usage: sbatch --array=0-(N-1) sortie-batch.sbatch EXPERIMENT.ron OUT_DIR}
K=${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=0-N)}
N=${SLURM_ARRAY_TASK_COUNT:?run this as a job array}
SORTIE=${SORTIE:-./target/release/sortie}

"$SORTIE" batch "$EXPERIMENT" \
    --out "$OUT/shard-$K" \
    --shard "$K/$N" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --resume
