#!/usr/bin/env python3
"""Times PyBullet 3.2.7's TinyRenderer (the reference system's CPU renderer) drawing the two chase
views of the comparison, 480 x 480 each, on the article's map with PyBullet's own Husky.

Reads `pathreel plan --json` on stdin and prints one JSON line: median milliseconds for the pair
of views. Needs `pip install pybullet==3.2.7 numpy`.
"""
import json
import math
import statistics
import sys
import time

import pybullet as p
import pybullet_data

SIZE, BEHIND, ABOVE, FRAMES = 480, 3.5, 2.0, 40


def main():
    plan = json.load(sys.stdin)
    wps, cell, rows = plan["waypoints"], plan["cell_size_m"], plan["rows"]
    p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    p.loadURDF("plane.urdf")
    wall_shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[cell / 2, cell / 2, 0.25])
    wall_visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[cell / 2, cell / 2, 0.25], rgbaColor=[0.6, 0.6, 0.6, 1])
    for r, c in plan["walls"]:
        p.createMultiBody(0, wall_shape, wall_visual, basePosition=[(c + 0.5) * cell, (rows - 1 - r + 0.5) * cell, 0.25])
    yaw = math.atan2(wps[1][1] - wps[0][1], wps[1][0] - wps[0][0])
    huskies = [
        p.loadURDF("husky/husky.urdf", [wps[0][0], wps[0][1], 0.1], p.getQuaternionFromEuler([0, 0, yaw])),
        p.loadURDF("husky/husky.urdf", [wps[1][0], wps[1][1], 0.1], p.getQuaternionFromEuler([0, 0, yaw])),
    ]
    projection = p.computeProjectionMatrixFOV(60, 1.0, 0.1, 200)

    def chase_view(body):
        (x, y, _), q = p.getBasePositionAndOrientation(body)
        heading = p.getEulerFromQuaternion(q)[2]
        fx, fy = math.cos(heading), math.sin(heading)
        eye = [x - BEHIND * fx, y - BEHIND * fy, ABOVE]
        target = [x + fx, y + fy, 0.2]
        view = p.computeViewMatrix(eye, target, [0, 0, 1])
        p.getCameraImage(SIZE, SIZE, view, projection, renderer=p.ER_TINY_RENDERER)

    for body in huskies:  # warm-up
        chase_view(body)
    timings = []
    for _ in range(FRAMES):
        started = time.perf_counter()
        for body in huskies:
            chase_view(body)
        timings.append(time.perf_counter() - started)
    print()  # PyBullet's C code prints link names without a newline.
    print(json.dumps({"views": 2, "size": SIZE, "frames": FRAMES, "median_ms": statistics.median(timings) * 1e3}))


if __name__ == "__main__":
    main()
