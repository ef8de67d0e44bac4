#!/usr/bin/env bash
# One robot description in pathreel and in PyBullet 3.2.7, side by side on the article's map: the
# open loop's first turn (commanded 45°) and the closed loop's time, goal error and wall-contact
# steps. Not part of CI (it needs PyBullet, and the description is the user's).
#
#   benches/pybullet/side_by_side.sh EXPANDED.urdf [PACKAGE_FOLDER ...]
#
# EXPANDED.urdf is what ROS's `xacro` (or PyPI's `xacrodoc`) writes; its package:// paths are
# looked up under the PACKAGE_FOLDERs, for both. Needs: pip install pybullet==3.2.7 numpy
set -euo pipefail
cd "$(dirname "$0")/../.."
urdf=$(realpath "$1")
shift
packages=("$@")
cargo build --release --quiet
bin=target/release/pathreel
list=$(printf '"%s",' "${packages[@]/#/}" | sed 's/,$//')
set_args=(--set "robot.urdf=$urdf" --set "robot.package_path=[${list}]")
for mode in open closed; do
    echo "pathreel $mode: $("$bin" "${set_args[@]}" run --robot husky --mode "$mode" --json |
        grep -E '"(reached|time_s|goal_error_m|wall_contact_steps|first_turn_deg)"' | tr -d '\n ')"
done
pb_args=(--urdf "$urdf")
for folder in "${packages[@]}"; do pb_args+=(--package-path "$folder"); done
echo "pybullet: $("$bin" plan --json | python3 benches/pybullet/baseline.py "${pb_args[@]}" | grep -o '{.*}' | tail -n 1)"
