#!/usr/bin/env bash
# One shard of a sweep, as a CI matrix job or a batch array task runs it: its rows go to
# OUT/shard-K/rows.jsonl as they finish, a rerun of the same shard resumes where the last one
# stopped, and the shard's document goes to OUT/shard-K.json for scripts/sweep-merge.sh.
#
# usage: scripts/sweep-shard.sh K N OUT
#   SWEEP     the sweep's arguments, e.g. "--robot husky --vary control.k_omega=1:5:1"
#   PATHREEL  the pathreel binary (default: pathreel on the PATH)
set -euo pipefail
if [ $# -ne 3 ]; then
    echo "usage: $0 K N OUT (the sweep's arguments in \$SWEEP)" >&2
    exit 2
fi
k=$1 n=$2 out=$3
bin=${PATHREEL:-pathreel}
mkdir -p "$out"
resume=()
[ -f "$out/shard-$k/rows.jsonl" ] && resume=(--resume)
# shellcheck disable=SC2086 # SWEEP is a list of arguments
"$bin" sweep $SWEEP --quiet --shard "$k/$n" --out "$out/shard-$k" "${resume[@]}" --json \
    > "$out/shard-$k.json.part"
mv "$out/shard-$k.json.part" "$out/shard-$k.json"
