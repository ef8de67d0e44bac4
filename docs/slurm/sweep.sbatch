#!/bin/bash
# One shard of a sweep per array task (docs/slurm/submit.sh submits it with the merge job).
# The sweep's arguments come in $SWEEP, the binary in $PATHREEL; the output folder is $1 and
# the number of shards $2 (a task resubmitted alone still runs its shard of N).
#SBATCH --job-name=pathreel-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
set -euo pipefail
exec "$PATHREEL_ROOT/scripts/sweep-shard.sh" "$SLURM_ARRAY_TASK_ID" "$2" "$1"
