#!/usr/bin/env bash
# The Husky's closed-loop run in pathreel, MuJoCo 4.1.0 and PyBullet 3.2.7 in one go: µs per
# physics step (best of six interleaved rounds) and whole-process time, with the ratios.
# Installs mujoco, pybullet (for its husky.urdf) and numpy into target/mujoco-venv on first use.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/mujoco-venv
if [[ ! -x $venv/bin/python ]] || ! "$venv/bin/python" -c "import mujoco, pybullet_data" 2>/dev/null; then
  echo "installing mujoco==4.1.0 pybullet==3.2.7 numpy into $venv" >&2
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet mujoco==4.1.0 pybullet==3.2.7 numpy
fi
cargo build --release --quiet
bin=target/release/pathreel
plan=$(mktemp)
trap 'rm -f "$plan"' EXIT
"$bin" plan --json >"$plan"
"$venv/bin/python" benches/mujoco/rounds.py "$bin" "$plan" "${ROUNDS:-6}"
