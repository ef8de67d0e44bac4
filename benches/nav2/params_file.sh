#!/usr/bin/env bash
# Runs the Husky on the article's map from a Nav2 params file as it is (nav2_bringup's
# nav2_params.yaml, say), with its MPPI controller, then with its FollowPath replaced by Nav2's
# RPP example block (from nav2_regulated_pure_pursuit_controller's README, given as the second
# argument: a YAML file holding `controller_server: ros__parameters: ... FollowPath: ...`).
# The published files are not part of pathreel: fetch them yourself.
#
#   benches/nav2/params_file.sh nav2_params.yaml rpp_block.yaml
set -euo pipefail
params=${1:?usage: $0 nav2_params.yaml [rpp_block.yaml]}
root=$(cd "$(dirname "$0")/../.." && pwd)
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
pathreel="$root/target/release/pathreel"
echo "== $params as it is"
"$pathreel" run --robot husky --set "control.nav2_params=$(realpath "$params")" --json
if [[ $# -ge 2 ]]; then
    swapped=$(mktemp --suffix=.yaml)
    trap 'rm -f "$swapped"' EXIT
    python3 - "$params" "$2" "$swapped" <<'PY'
import sys
full, block, out = (open(sys.argv[1]).read(), open(sys.argv[2]).read(), sys.argv[3])
follow = block[block.index("    FollowPath:"):]
start = full.index("    FollowPath:\n")
# FollowPath ends where the next top-level section starts.
end = min(i for i in (full.find("\n" + c, start) for c in "abcdefghijklmnopqrstuvwxyz") if i > 0)
open(out, "w").write(full[:start] + follow.rstrip() + "\n" + full[end:])
PY
    echo "== $params with FollowPath switched to RPP"
    "$pathreel" run --robot husky --set "control.nav2_params=$swapped" --json
fi
