#!/usr/bin/env bash
# Times the Husky closed-loop run in pathreel and in PyBullet 3.2.7 in one go and prints the ratio.
# Needs: pip install pybullet==3.2.7 numpy
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
bin=target/release/pathreel
ours=$("$bin" bench physics --repeat 5)
echo "$ours"
ours_ms=$(echo "$ours" | awk '/wall time/ {print $3}')
theirs=$("$bin" plan --json | python3 benches/pybullet/baseline.py | grep -o "{.*}" | tail -n 1)
echo "pybullet: $theirs"
python3 - "$ours_ms" "$theirs" <<'PY'
import json, sys
ours_ms = float(sys.argv[1])
theirs = json.loads(sys.argv[2])
print(f"pybullet wall time: {theirs['wall_time_s'] * 1e3:.1f} ms for {theirs['physics_steps']} steps")
print(f"pathreel wall time: {ours_ms:.1f} ms")
print(f"speed-up: {theirs['wall_time_s'] * 1e3 / ours_ms:.1f}x")
PY
