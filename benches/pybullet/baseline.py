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

import pybullet as p
import pybullet_data

TREAD, V_MAX, V_CRUISE, K_OMEGA = 0.555, 1.0, 0.8, 2.0
GATE, R_SWITCH, GOAL_TOL = math.radians(30.0), 0.5, 0.1
PHYSICS_HZ, CONTROL_HZ, TIMEOUT_S, WHEEL_R = 240, 20, 120.0, 0.17775


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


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
    target, done, t, contacts, ticks = 1, False, 0.0, 0, 0
    while not done and ticks < TIMEOUT_S * CONTROL_HZ:
        (x, y, _), q = p.getBasePositionAndOrientation(husky)
        yaw = p.getEulerFromQuaternion(q)[2]
        v_l = v_r = 0.0
        last = len(wps) - 1
        radius = GOAL_TOL if target == last else R_SWITCH
        if math.hypot(wps[target][0] - x, wps[target][1] - y) < radius:
            if target == last:
                done = True
            else:
                target += 1
        if not done:
            err = wrap(math.atan2(wps[target][1] - y, wps[target][0] - x) - yaw)
            w = K_OMEGA * err
            v = V_CRUISE if abs(err) < GATE else 0.0
            v_l, v_r = v - w * TREAD / 2, v + w * TREAD / 2
            m = max(abs(v_l), abs(v_r))
            if m > V_MAX:
                v_l, v_r = v_l * V_MAX / m, v_r * V_MAX / m
        command(v_l, v_r)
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
        "reached": done,
        "time_s": ticks / CONTROL_HZ,
        "goal_error_m": math.hypot(wps[-1][0] - x, wps[-1][1] - y),
        "wall_contact_steps": contacts,
    }))


if __name__ == "__main__":
    main()
