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
# The whole command's wall time per frame, without and with the MP4.
clip_ms=$(echo "$ours" | awk '/^whole clip, PNG \+ GIF:/ {for (i = 1; i <= NF; i++) if ($i ~ /ms\/frame/) print $(i - 1)}' | tr -d '=')
mp4_ms=$(echo "$ours" | awk '/^whole clip, PNG \+ GIF \+ MP4:/ {for (i = 1; i <= NF; i++) if ($i ~ /ms\/frame/) print $(i - 1)}' | tr -d '=')
theirs=$("$bin" plan --json | python3 benches/pybullet/camera.py | grep -o "{.*}" | tail -n 1)
echo "pybullet tinyrenderer: $theirs"
python3 - "$frame_ms" "$theirs" "$clip_ms" "$mp4_ms" <<'PY'
import json, sys
ours = float(sys.argv[1])
theirs = json.loads(sys.argv[2])["median_ms"]
print(f"pybullet, two 480x480 chase views: {theirs:.1f} ms")
print(f"pathreel, full 1440x480 comparison frame (render + readback + FXAA + labels + PNG, one after another): {ours:.1f} ms: {theirs / ours:.1f}x")
clip = float(sys.argv[3])
print(f"pathreel, the whole render command per frame (PNG + GIF, both cores): {clip:.1f} ms: {theirs / clip:.1f}x")
mp4 = float(sys.argv[4])
print(f"pathreel, the whole render command per frame (PNG + GIF + MP4): {mp4:.1f} ms: {theirs / mp4:.1f}x")
PY
