#!/bin/bash
# A crashsweep sweep as a Slurm job array: one shard per array task, then a merge.
#
# Install once, on a machine that shares its file system with the compute nodes. Either install
# the binary from the repository root (it lands in ~/.cargo/bin, which must then be on the
# compute nodes' PATH):
#   cargo install --path .
# or build it in place and point CRASHSWEEP at the binary (sbatch passes the submitting shell's
# environment on by default, unless the site sets --export otherwise):
#   cargo build --release
#   export CRASHSWEEP=$PWD/target/release/crashsweep
# The script runs ${CRASHSWEEP:-crashsweep}.
#
# Run from the repository root (relative paths resolve in the directory sbatch was called from):
#   sbatch --array=0-15 deploy/slurm_sweep.sh configs/sweep_default.toml results
#   # when all tasks are done:
#   crashsweep merge results/merged results/shard-*
# Arguments: CONFIG (default configs/sweep_default.toml), RESULTS (default results), then any
# further crashsweep options, passed on as they are (e.g. --force, --precision f32).
#
# Shards: crashsweep reads its shard from the job array, no --shard needed. The shard index is
# SLURM_ARRAY_TASK_ID minus SLURM_ARRAY_TASK_MIN and the count is SLURM_ARRAY_TASK_COUNT, so
# --array=0-15 and --array=1-16 both run shards 0..15 of 16. The range must be contiguous (no
# step such as 0-15:2, no list with gaps); a throttle such as 0-15%4 is fine. Each task writes
# RESULTS/shard-INDEX, INDEX being that same shard index.
#
# Output directories: two tasks can never write the same output directory: crashsweep takes an
# exclusive lock on --out, and a second writer exits with code 2. An existing directory is never
# replaced: a rerun into an existing shard directory needs --force, e.g. the whole array again:
#   sbatch --array=0-15 deploy/slurm_sweep.sh configs/sweep_default.toml results --force
# A task that failed leaves no shard directory (results are moved into place only when
# complete). Rerun one shard with an explicit --shard (on a GPU node, e.g. under srun --gpus=1),
# not as a one-task array: --array=3 has MIN 3 and COUNT 1, i.e. shard 0 of 1, the whole sweep:
#   crashsweep sweep configs/sweep_default.toml --out results/shard-3 --shard 3/16
#SBATCH --job-name=crashsweep
#SBATCH --cpus-per-task=8
#SBATCH --gpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=crashsweep-%A_%a.log
set -euo pipefail
CONFIG=${1:-configs/sweep_default.toml}
RESULTS=${2:-results}
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-N (one task per shard)}"
: "${SLURM_ARRAY_TASK_MIN:?submit with sbatch --array=0-N (one task per shard)}"
SHARD=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN))
mkdir -p "$RESULTS"
"${CRASHSWEEP:-crashsweep}" sweep "$CONFIG" --out "$RESULTS/shard-$SHARD" --backend auto "${@:3}"
