#!/usr/bin/env bash
# Joins the shards scripts/sweep-shard.sh wrote into OUT into exactly the unsharded sweep:
# OUT/sweep/sweep.json, sweep.csv and sweep.png.
#
# usage: scripts/sweep-merge.sh OUT        PATHREEL: the binary (default: pathreel on the PATH)
set -euo pipefail
if [ $# -ne 1 ]; then
    echo "usage: $0 OUT" >&2
    exit 2
fi
out=$1
"${PATHREEL:-pathreel}" merge "$out"/shard-*.json --out "$out/sweep"
