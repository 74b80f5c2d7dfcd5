#!/bin/bash
# Merge the shards deploy/slurm_shards.sh wrote, as a job that waits for the array:
#   jid=$(sbatch --parsable --array=0-15 deploy/slurm_shards.sh sweep configs/sweep_default.toml results)
#   sbatch --dependency=afterok:$jid deploy/slurm_merge.sh results
# Arguments: RESULTS (default results), MERGED (default RESULTS/merged), then any further
# `crashsweep merge` options (e.g. --force to replace an earlier merge, --allow-mixed). A
# missing or damaged shard makes the merge refuse (exit 2) naming it: rerun that shard (see
# deploy/slurm_shards.sh) and submit the merge again.
#SBATCH --job-name=crashsweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=crashsweep-%x-%j.log
set -euo pipefail
RESULTS=${1:-results}
MERGED=${2:-$RESULTS/merged}
shopt -s nullglob
shards=("$RESULTS"/shard-*)
if [ ${#shards[@]} -eq 0 ]; then
    echo "no shard directories in $RESULTS (expected $RESULTS/shard-0 ...)" >&2
    exit 2
fi
exec "${CRASHSWEEP:-crashsweep}" merge "$MERGED" "${shards[@]}" "${@:3}"
