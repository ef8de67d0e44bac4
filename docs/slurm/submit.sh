#!/usr/bin/env bash
# Submits a sweep to Slurm: an array of N tasks, one shard each (docs/slurm/sweep.sbatch), and
# a merge job that runs once every task has succeeded. Prints the two job ids.
#
# usage: docs/slurm/submit.sh N OUT
#   SWEEP     the sweep's arguments, e.g. "--robot husky --vary control.k_omega=1:5:1"
#   PATHREEL  the pathreel binary (default: pathreel on the PATH)
# A task that fails or is killed leaves its rows in OUT/shard-K/rows.jsonl; resubmit it alone
# (sbatch --array=K docs/slurm/sweep.sbatch OUT N) and it resumes; then merge again with
# sbatch --dependency=afterok:JOB --wrap "scripts/sweep-merge.sh OUT".
set -euo pipefail
if [ $# -ne 2 ]; then
    echo "usage: $0 N OUT (the sweep's arguments in \$SWEEP)" >&2
    exit 2
fi
n=$1 out=$2
PATHREEL_ROOT=$(cd "$(dirname "$0")/../.." && pwd)
export PATHREEL_ROOT SWEEP PATHREEL="${PATHREEL:-pathreel}"
mkdir -p "$out"
array=$(sbatch --parsable --array="1-$n" --output="$out/slurm-%A_%a.out" \
    "$PATHREEL_ROOT/docs/slurm/sweep.sbatch" "$out" "$n")
merge=$(sbatch --parsable --kill-on-invalid-dep=yes --dependency="afterok:$array" \
    --output="$out/slurm-merge-%j.out" --wrap "$PATHREEL_ROOT/scripts/sweep-merge.sh $out")
echo "$array $merge"
