#!/usr/bin/env bash
# Fetches three robots' descriptions as their makers publish them (Clearpath's Husky and Jackal,
# ROBOTIS' TurtleBot3) and drives each closed loop on the article's map, printing what happened.
# Not part of CI: it needs the network, and the descriptions are not pathreel's to ship.
#
#   benches/robots/published.sh [WORKSPACE]     (default: a temporary folder)
#
# GIT_BASE (default https://github.com) is where the repositories are cloned from.
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
ws=${1:-$(mktemp -d)}
base=${GIT_BASE:-https://github.com}
mkdir -p "$ws/src"
fetch() { # repo branch: every package of the repository (a folder with a package.xml) into src
    local dir="$ws/checkouts/${1//\//_}"
    [[ -d $dir ]] || git clone --quiet --depth 1 --branch "$2" "$base/$1" "$dir" ||
        { echo "cannot clone $base/$1 ($2)" >&2; return; }
    for package in "$dir"/*/package.xml; do
        ln -sfn "$(dirname "$package")" "$ws/src/$(basename "$(dirname "$package")")"
    done
}
fetch husky/husky humble-devel
fetch jackal/jackal foxy-devel
fetch ros-drivers/velodyne_simulator foxy-devel # velodyne_description, which the Jackal includes
fetch ROBOTIS-GIT/turtlebot3 main
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
pathreel="$root/target/release/pathreel"
run() { # label urdf [--set ...]
    local label=$1 urdf=$2
    shift 2
    echo "== $label"
    "$pathreel" --set "robot.urdf=$urdf" --set "robot.package_path=[\"$ws/src\"]" "$@" \
        run --robot husky --json 2>&1 | grep -E '^  "(reached|time_s|wall_contact_steps)"|^error' || true
}
run "Clearpath Husky" "$ws/src/husky_description/urdf/husky.urdf.xacro" \
    --set 'robot.xacro_args={gazebo_controllers="none"}'
run "Clearpath Jackal" "$ws/src/jackal_description/urdf/jackal.urdf.xacro" \
    --set 'robot.xacro_args={gazebo_controllers="none"}'
tb3=(--set map.cell_size_m=0.3 --set control.v_cruise=0.2 --set control.v_max=0.22
    --set physics.solver_iterations=8 --set physics.pgs_iterations=4)
run "TurtleBot3 Burger (0.3 m cells, 0.2 m/s, 8 substeps x 4 passes, heading, r_switch 0.05 m)" \
    "$ws/src/turtlebot3_description/urdf/turtlebot3_burger.urdf" "${tb3[@]}" \
    --set control.r_switch_m=0.05
run "TurtleBot3 Burger (0.3 m cells, 0.2 m/s, 8 substeps x 4 passes, pure pursuit)" \
    "$ws/src/turtlebot3_description/urdf/turtlebot3_burger.urdf" "${tb3[@]}" \
    --set 'control.follower="pure_pursuit"' --set control.lookahead_m=0.2
