#!/usr/bin/env python3
"""Times the article's closed-loop Husky run in PyBullet 3.2.7, the reference system.

Reads `pathreel plan --json` on stdin (waypoints, walls, cell size), runs the same follower at 20 Hz
on PyBullet's own Husky (pybullet_data/husky/husky.urdf) at 240 Hz with a wall-contact check every
step, and prints one JSON line: wall time, physics steps, steps per second and the run's outcome.
Needs `pip install pybullet==3.2.7 numpy`.
"""
import json
import math
import sys
import time
from pathlib import Path

import pybullet as p
import pybullet_data

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from article_follower import CONTROL_HZ, PHYSICS_HZ, TIMEOUT_S, WHEEL_R, Follower  # noqa: E402


def main():
    plan = json.load(sys.stdin)
    wps, cell, rows = plan["waypoints"], plan["cell_size_m"], plan["rows"]
    p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    p.setGravity(0, 0, -9.81)
    p.setTimeStep(1.0 / PHYSICS_HZ)
    p.loadURDF("plane.urdf")
    wall_shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[cell / 2, cell / 2, 0.25])
    walls = [
        p.createMultiBody(0, wall_shape, basePosition=[(c + 0.5) * cell, (rows - 1 - r + 0.5) * cell, 0.25])
        for r, c in plan["walls"]
    ]
    yaw0 = math.atan2(wps[1][1] - wps[0][1], wps[1][0] - wps[0][0])
    husky = p.loadURDF("husky/husky.urdf", [wps[0][0], wps[0][1], 0.1], p.getQuaternionFromEuler([0, 0, yaw0]))
    wheels = {"left": [2, 4], "right": [3, 5]}

    def command(v_l, v_r):
        for side, speed in (("left", v_l), ("right", v_r)):
            for j in wheels[side]:
                p.setJointMotorControl2(husky, j, p.VELOCITY_CONTROL, targetVelocity=speed / WHEEL_R, force=500)

    started = time.perf_counter()
    command(0, 0)
    steps = 0
    for _ in range(PHYSICS_HZ):
        p.stepSimulation()
        steps += 1
    follower, contacts, ticks = Follower(wps), 0, 0
    while not follower.done and ticks < TIMEOUT_S * CONTROL_HZ:
        (x, y, _), q = p.getBasePositionAndOrientation(husky)
        command(*follower.tick(x, y, p.getEulerFromQuaternion(q)[2]))
        for _ in range(PHYSICS_HZ // CONTROL_HZ):
            p.stepSimulation()
            steps += 1
            if any(p.getContactPoints(husky, wall) for wall in walls):
                contacts += 1
        ticks += 1
    elapsed = time.perf_counter() - started
    (x, y, _), _ = p.getBasePositionAndOrientation(husky)
    print()  # PyBullet's C code prints link names without a newline.
    print(json.dumps({
        "wall_time_s": elapsed,
        "physics_steps": steps,
        "steps_per_s": steps / elapsed,
        **follower.outcome(ticks, x, y, contacts),
    }))


if __name__ == "__main__":
    main()
