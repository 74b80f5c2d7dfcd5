#!/bin/bash
# A crashsweep sweep as a Slurm job array: one shard per array task, then a merge.
#   sbatch --array=0-15 deploy/slurm_sweep.sh configs/sweep_default.toml results
#   # when all tasks are done:
#   crashsweep merge results/merged results/shard-*
# The shard index comes from SLURM_ARRAY_TASK_ID and the count from SLURM_ARRAY_TASK_COUNT.
#SBATCH --job-name=crashsweep
#SBATCH --cpus-per-task=8
#SBATCH --gpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=crashsweep-%A_%a.log
set -euo pipefail
CONFIG=${1:-configs/sweep_default.toml}
RESULTS=${2:-results}
mkdir -p "$RESULTS"
crashsweep sweep "$CONFIG" --out "$RESULTS/shard-$SLURM_ARRAY_TASK_ID" --backend auto
