#!/usr/bin/env python3
"""Times the article's closed-loop Husky run in MuJoCo, the engine people pick for fast physics.

Reads `pathreel plan --json` on stdin (waypoints, walls, cell size) and builds the same world as
benches/pybullet/baseline.py: PyBullet 3.2.7's own `husky/husky.urdf` compiled by MuJoCo (its
static links fused into the chassis: one chassis and four wheel bodies), a ground plane, one box per
wall cell, 1/240 s steps, a velocity actuator on every wheel and a contact sensor between the robot
and the walls evaluated at every step. The article's heading follower runs in Python at 20 Hz.
Prints one JSON line: the time of the steps, physics steps, µs per step and the run's outcome.

Two facts this world needs: velocity actuators with kv = 100 N·m·s/rad (kv = 1000 launches the
Husky into the air), and an armature (rotor inertia) of 1 kg·m² on the wheel joints: with it a
commanded 45° turn in place turns the Husky 26.2° (PyBullet 20.5°), without it 103° the wrong way.
Needs `pip install mujoco==4.1.0 pybullet==3.2.7 numpy` (pybullet only for its husky.urdf).
"""
import json
import math
import re
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import pybullet_data

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from article_follower import CONTROL_HZ, PHYSICS_HZ, TIMEOUT_S, WHEEL_R, Follower  # noqa: E402

KV, ARMATURE = 100.0, 1.0
WHEELS = {"left": ["front_left_wheel", "rear_left_wheel"], "right": ["front_right_wheel", "rear_right_wheel"]}


def husky_mjcf(husky_dir: Path) -> ET.Element:
    """PyBullet's husky.urdf as MJCF: the `$(optenv NAME default)` leftovers replaced by their
    defaults (as PyBullet reads them), visuals dropped, every link kept as a body."""
    urdf = (husky_dir / "husky.urdf").read_text()
    urdf = re.sub(r"\$\(optenv \w+ ([^)]*)\)", r"\1", urdf)
    compiler = (
        f'<mujoco><compiler meshdir="{husky_dir / "meshes"}" discardvisual="true" fusestatic="false"/></mujoco>'
    )
    urdf = re.sub(r"(<robot[^>]*>)", r"\1" + compiler, urdf, count=1)
    model = mujoco.MjModel.from_xml_string(urdf)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "husky.xml"
        mujoco.mj_saveLastXML(str(path), model)
        return ET.parse(path).getroot()


def build_world(plan, husky_dir: Path) -> mujoco.MjModel:
    root = husky_mjcf(husky_dir)
    cell, rows = plan["cell_size_m"], plan["rows"]
    wps = plan["waypoints"]
    # Now the chassis has a free joint, static links fuse into it.
    root.find("compiler").set("fusestatic", "true")
    ET.SubElement(root, "option", timestep=repr(1.0 / PHYSICS_HZ), gravity="0 0 -9.81")
    world = root.find("worldbody")
    base = world.find("body")
    yaw0 = math.atan2(wps[1][1] - wps[0][1], wps[1][0] - wps[0][0])
    base.set("pos", f"{wps[0][0]} {wps[0][1]} 0.1")
    base.set("quat", f"{math.cos(yaw0 / 2)} 0 0 {math.sin(yaw0 / 2)}")
    base.insert(0, ET.Element("freejoint", name="root"))
    for joint in base.iter("joint"):
        joint.set("armature", repr(ARMATURE))
    world.insert(0, ET.Element("geom", name="ground", type="plane", size="0 0 1"))
    walls = ET.SubElement(world, "body", name="walls")
    for r, c in plan["walls"]:
        x, y = (c + 0.5) * cell, (rows - 1 - r + 0.5) * cell
        ET.SubElement(walls, "geom", type="box", size=f"{cell / 2} {cell / 2} 0.25", pos=f"{x} {y} 0.25")
    actuators = ET.SubElement(root, "actuator")
    for side in ("left", "right"):
        for joint in WHEELS[side]:
            ET.SubElement(actuators, "velocity", name=joint, joint=joint, kv=repr(KV), forcelimited="true",
                          forcerange="-500 500")
    sensors = ET.SubElement(root, "sensor")
    ET.SubElement(sensors, "contact", name="wall_contact", subtree1=base.get("name"), body2="walls",
                  data="found", num="1")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def main():
    plan = json.load(sys.stdin)
    wps = plan["waypoints"]
    started = time.perf_counter()
    model = build_world(plan, Path(pybullet_data.getDataPath()) / "husky")
    data = mujoco.MjData(model)
    built = time.perf_counter()
    actuator = {side: [model.actuator(j).id for j in WHEELS[side]] for side in WHEELS}
    contact = model.sensor("wall_contact").adr[0]

    def command(v_l, v_r):
        for side, speed in (("left", v_l), ("right", v_r)):
            for a in actuator[side]:
                data.ctrl[a] = speed / WHEEL_R

    def pose():
        x, y = data.qpos[0], data.qpos[1]
        w, qx, qy, qz = data.qpos[3:7]
        return x, y, math.atan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))

    command(0, 0)
    steps = 0
    for _ in range(PHYSICS_HZ):
        mujoco.mj_step(model, data)
        steps += 1
    follower, contacts, ticks = Follower(wps), 0, 0
    while not follower.done and ticks < TIMEOUT_S * CONTROL_HZ:
        command(*follower.tick(*pose()))
        for _ in range(PHYSICS_HZ // CONTROL_HZ):
            mujoco.mj_step(model, data)
            steps += 1
            if data.sensordata[contact] > 0:
                contacts += 1
        ticks += 1
    finished = time.perf_counter()
    x, y, _ = pose()
    print(json.dumps({
        "build_s": built - started,
        "steps_s": finished - built,
        "physics_steps": steps,
        "us_per_step": (finished - built) / steps * 1e6,
        **follower.outcome(ticks, x, y, contacts),
    }))


if __name__ == "__main__":
    main()
