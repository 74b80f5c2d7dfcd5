#!/bin/bash
# A crashsweep sweep or sensitivity study as a Slurm job array: one shard per array task. Then
# merge the shards with deploy/slurm_merge.sh, as a job that waits for the array.
#
# On a cluster, from the repository root (relative paths resolve in the directory sbatch was
# called from):
#   jid=$(sbatch --parsable --array=0-15 deploy/slurm_shards.sh sweep configs/sweep_default.toml results)
#   sbatch --dependency=afterok:$jid deploy/slurm_merge.sh results
#   # results/merged holds the merged sweep; crashsweep-*.log the tasks' logs
# A sensitivity study: the same with `sensitivity configs/sensitivity_default.toml`.
#
# Arguments: KIND (sweep or sensitivity), CONFIG, RESULTS (default results), then any further
# crashsweep options, passed on as they are (e.g. --backend cpu, --precision f32, --force):
# the script adds only --out, --shard and --resume.
#
# The binary: ${CRASHSWEEP:-crashsweep} (`cargo install --path .` puts it in ~/.cargo/bin, which
# the compute nodes' PATH must hold; or `cargo build --release` and
# `export CRASHSWEEP=$PWD/target/release/crashsweep`: sbatch passes the submitting shell's
# environment on unless the site says otherwise).
#
# CPUs: the CPU path runs one thread per CPU of the allocation (--cpus-per-task, below or on the
# sbatch command line). GPUs: CPU-only by default, so the script runs on any partition; on GPU
# nodes uncomment the --gpus-per-task line (delete one '#'), or give sbatch --gpus-per-task=1,
# and pass --backend gpu (a config's backend = "auto" takes the GPU when it finds one).
#
# Shards: task i of an array --array=A-B (contiguous; a throttle such as 0-15%4 is fine) runs
# shard i - A of B - A + 1 into RESULTS/shard-INDEX. A task that failed leaves no shard
# directory (results are moved into place only when complete), and merge names the shards it
# lacks. Rerun one as part of the same set, with its index and the set's count given explicitly:
#   SHARD=3 SHARDS=16 sbatch deploy/slurm_shards.sh sweep configs/sweep_default.toml results
# then submit the merge again.
#
# Pre-emption: a task is requeued when its node is pre-empted or fails (--requeue), and the
# script passes --resume, so the requeued task (or a rerun of its shard as above) continues
# from the last checkpoint its earlier attempt kept (every 60 s by default; pass
# --checkpoint-interval to change it) instead of starting again. Its log is appended to
# (--open-mode=append): every attempt's lines stay. RESUME=0 starts a shard again instead
# (after a config change, which a resume refuses).
#
# Output directories: two tasks never write one directory (crashsweep locks --out; a second
# writer exits 2). An existing shard directory is replaced only with --force.
#SBATCH --job-name=crashsweep
#SBATCH --cpus-per-task=2
##SBATCH --gpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=crashsweep-%x-%A_%a.log
set -euo pipefail
KIND=${1:-}
case "$KIND" in
    sweep | sensitivity) ;;
    *)
        echo "usage: sbatch --array=0-N deploy/slurm_shards.sh sweep|sensitivity CONFIG [RESULTS] [crashsweep options]" >&2
        exit 2
        ;;
esac
CONFIG=${2:?a $KIND config}
RESULTS=${3:-results}
if [ -n "${SHARD:-}${SHARDS:-}" ]; then
    : "${SHARD:?SHARDS is set: set SHARD too (the shard to rerun, 0 to SHARDS - 1)}"
    : "${SHARDS:?SHARD is set: set SHARDS too (the count of the set it belongs to)}"
    INDEX=$SHARD
    COUNT=$SHARDS
else
    : "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-N (one task per shard), or set SHARD and SHARDS}"
    if [ "${SLURM_ARRAY_TASK_STEP:-1}" != 1 ]; then
        echo "the array has a step (${SLURM_ARRAY_TASK_STEP}): give it as a contiguous range, e.g. --array=0-15" >&2
        exit 2
    fi
    INDEX=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN))
    COUNT=$SLURM_ARRAY_TASK_COUNT
fi
# The CPU path's threads: the allocation's CPUs, not the node's.
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
    export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
RESUME_ARG=(--resume)
if [ "${RESUME:-1}" = 0 ]; then
    RESUME_ARG=()
fi
for a in "${@:4}"; do
    if [ "$a" = --resume ]; then
        RESUME_ARG=()
    fi
done
if [ "${SLURM_RESTART_COUNT:-0}" -gt 0 ]; then
    echo "crashsweep: task requeued (restart ${SLURM_RESTART_COUNT}) on $(hostname -s)" >&2
fi
mkdir -p "$RESULTS"
exec "${CRASHSWEEP:-crashsweep}" "$KIND" "$CONFIG" --out "$RESULTS/shard-$INDEX" --shard "$INDEX/$COUNT" "${RESUME_ARG[@]}" "${@:4}"
