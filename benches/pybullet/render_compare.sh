#!/usr/bin/env bash
# Times pathreel's comparison frame and the whole default clip, and PyBullet 3.2.7's TinyRenderer
# drawing the two 480 x 480 chase views, in one go; prints the ratio.
# Needs: pip install pybullet==3.2.7 numpy
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
bin=target/release/pathreel
export NODEVICE_SELECT=1
ours=$("$bin" bench render --repeat 2)
echo "$ours"
frame_ms=$(echo "$ours" | awk '/^  frame/ {print $2}')
theirs=$("$bin" plan --json | python3 benches/pybullet/camera.py | grep -o "{.*}" | tail -n 1)
echo "pybullet tinyrenderer: $theirs"
python3 - "$frame_ms" "$theirs" <<'PY'
import json, sys
ours = float(sys.argv[1])
theirs = json.loads(sys.argv[2])["median_ms"]
print(f"pybullet, two 480x480 chase views: {theirs:.1f} ms")
print(f"pathreel, full 1440x480 comparison frame (render + readback + FXAA + labels + PNG): {ours:.1f} ms")
print(f"speed-up: {theirs / ours:.1f}x")
PY
