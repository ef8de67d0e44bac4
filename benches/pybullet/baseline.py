#!/usr/bin/env python3
"""Times the article's closed-loop Husky run in PyBullet 3.2.7, the reference system.

Reads `pathreel plan --json` on stdin (waypoints, walls, cell size), runs the same follower at 20 Hz
on PyBullet's own Husky (pybullet_data/husky/husky.urdf), or on the URDF `--urdf` names, at 240 Hz
with a wall-contact check every step, and prints one JSON line: wall time, physics steps, steps
per second and the run's outcome. With `--urdf` it also replays the open loop's first straight and
turn in a fresh world and adds the yaw change over that turn (`first_turn_deg`), as
`pathreel run --mode open` reports it.

`--urdf` takes an expanded URDF (ROS's `xacro` or PyPI's `xacrodoc` writes one); its
`package://NAME/...` paths are looked up as `NAME/package.xml` under each `--package-path`, and
`file://` paths are taken as they are. The drive wheels are its continuous joints, left and right by
the sign of their y; the tread is the distance between the two sides (`--tread` overrides), the
wheel radius their collision cylinder's. Needs `pip install pybullet==3.2.7 numpy`.
"""
import argparse
import json
import math
import re
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pybullet as p
import pybullet_data

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from article_follower import CONTROL_HZ, PHYSICS_HZ, TIMEOUT_S, TREAD, WHEEL_R, Follower  # noqa: E402

V_CRUISE, OMEGA_TURN = 0.8, 1.0


class Robot:
    """The URDF to load, its drive wheels (joint names by side), wheel radius and tread."""

    def __init__(self, urdf, package_path, tread):
        if urdf is None:
            self.path, self.names = "husky/husky.urdf", None
            self.radius, self.tread = WHEEL_R, tread or TREAD
            return
        text = Path(urdf).read_text()

        def package(match):
            name = match.group(1)
            for folder in package_path:
                for found in Path(folder).glob(f"**/{name}/package.xml"):
                    return str(found.parent) + "/"
            sys.exit(f"{urdf}: package `{name}` not found under {package_path}")

        text = re.sub(r"package://([^/]+)/", package, text).replace("file://", "")
        self.path = tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False).name
        Path(self.path).write_text(text)
        root = ET.fromstring(text)
        links = {l.get("name"): l for l in root.findall("link")}
        sides = {"left": [], "right": []}
        for joint in root.findall("joint"):
            if joint.get("type") != "continuous":
                continue
            origin = joint.find("origin")
            y = float(origin.get("xyz", "0 0 0").split()[1]) if origin is not None else 0.0
            sides["left" if y > 0 else "right"].append((joint.get("name"), y, joint.find("child").get("link")))
        if not sides["left"] or not sides["right"]:
            sys.exit(f"{urdf}: no drive wheels on both sides among its continuous joints")
        self.names = {side: [n for n, _, _ in wheels] for side, wheels in sides.items()}
        mean = lambda side: sum(y for _, y, _ in sides[side]) / len(sides[side])  # noqa: E731
        self.tread = tread or mean("left") - mean("right")
        child = links[sides["left"][0][2]]
        self.radius = float(child.find("collision/geometry/cylinder").get("radius"))

    def load(self, at, yaw):
        body = p.loadURDF(self.path, at, p.getQuaternionFromEuler([0, 0, yaw]))
        if self.names is None:
            return body, {"left": [2, 4], "right": [3, 5]}
        index = {p.getJointInfo(body, j)[1].decode(): j for j in range(p.getNumJoints(body))}
        return body, {side: [index[n] for n in names] for side, names in self.names.items()}


def world(plan, robot):
    """A fresh world with the plan's walls and the robot at its start, its wheels held."""
    wps, cell, rows = plan["waypoints"], plan["cell_size_m"], plan["rows"]
    p.resetSimulation()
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
    body, wheels = robot.load([wps[0][0], wps[0][1], 0.1], yaw0)

    def command(v_l, v_r):
        for side, speed in (("left", v_l), ("right", v_r)):
            for j in wheels[side]:
                p.setJointMotorControl2(body, j, p.VELOCITY_CONTROL, targetVelocity=speed / robot.radius, force=500)

    command(0, 0)
    return body, walls, command


def settle():
    """A second with the wheels held: the robot comes to rest on the ground."""
    for _ in range(PHYSICS_HZ):
        p.stepSimulation()


def yaw_of(body):
    return p.getEulerFromQuaternion(p.getBasePositionAndOrientation(body)[1])[2]


def first_turn(plan, robot):
    """The open loop's first straight, then its first turn: the yaw change over the turn (deg)."""
    wps = plan["waypoints"]
    body, _, command = world(plan, robot)
    settle()
    (ax, ay), (bx, by), (cx, cy) = wps[0], wps[1], wps[2]
    for _ in range(round(math.hypot(bx - ax, by - ay) / V_CRUISE * PHYSICS_HZ)):
        command(V_CRUISE, V_CRUISE)
        p.stepSimulation()
    turn = math.atan2(cy - by, cx - bx) - math.atan2(by - ay, bx - ax)
    turn = (turn + math.pi) % (2 * math.pi) - math.pi
    before = yaw_of(body)
    w = math.copysign(OMEGA_TURN, turn) * robot.tread / 2
    for _ in range(round(abs(turn) / OMEGA_TURN * PHYSICS_HZ)):
        command(-w, w)
        p.stepSimulation()
    change = (yaw_of(body) - before + math.pi) % (2 * math.pi) - math.pi
    return math.degrees(change), math.degrees(turn)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", help="an expanded URDF (default: PyBullet's own husky.urdf)")
    parser.add_argument("--package-path", action="append", default=[], help="where package:// packages are")
    parser.add_argument("--tread", type=float, help="the tread the follower works with (m)")
    args = parser.parse_args()
    plan = json.load(sys.stdin)
    robot = Robot(args.urdf, args.package_path, args.tread)
    p.connect(p.DIRECT)
    extra = {}
    if args.urdf:
        turned, commanded = first_turn(plan, robot)
        extra = {"first_turn_deg": turned, "commanded_turn_deg": commanded, "tread_m": robot.tread,
                 "wheel_radius_m": robot.radius}
    husky, walls, command = world(plan, robot)
    started = time.perf_counter()
    settle()
    steps = PHYSICS_HZ
    follower, contacts, ticks = Follower(plan["waypoints"], robot.tread), 0, 0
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
        **extra,
    }))


if __name__ == "__main__":
    main()
