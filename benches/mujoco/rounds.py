#!/usr/bin/env python3
"""The rounds of compare.sh: pathreel, MuJoCo and PyBullet timed in turn, best of each kept.

Usage: rounds.py PATHREEL_BIN PLAN_JSON ROUNDS. Per physics step: `pathreel bench physics`
(median of 3 runs, settling included) against benches/mujoco/baseline.py and
benches/pybullet/baseline.py (their loops, settling included). Whole process: `pathreel run
--robot husky --mode closed` (plans too) against each Python script run from start to exit on
the same plan (interpreter start and imports included).
"""
import json
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def timed(cmd, stdin=None):
    """Runs `cmd` to completion; returns (wall seconds, stdout)."""
    started = time.perf_counter()
    out = subprocess.run(cmd, stdin=stdin, capture_output=True, text=True, check=True).stdout
    return time.perf_counter() - started, out


def last_json(out):
    return json.loads(re.findall(r"\{.*\}", out)[-1])


def main():
    binary, plan, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
    python = sys.executable
    best = {}

    def keep(key, value):
        best[key] = min(best.get(key, value), value)

    for k in range(rounds):
        _, out = timed([binary, "bench", "physics", "--repeat", "3"])
        keep("pathreel_step", float(re.search(r"µs/step:\s+([\d.]+)", out).group(1)))
        with open(plan) as f:
            wall, out = timed([python, str(HERE / "baseline.py")], stdin=f)
        mujoco = last_json(out)
        keep("mujoco_step", mujoco["us_per_step"])
        keep("mujoco_process", wall)
        with open(plan) as f:
            wall, out = timed([python, str(HERE.parent / "pybullet" / "baseline.py")], stdin=f)
        pybullet = last_json(out)
        keep("pybullet_step", pybullet["wall_time_s"] / pybullet["physics_steps"] * 1e6)
        keep("pybullet_process", wall)
        wall, _ = timed([binary, "run", "--robot", "husky", "--mode", "closed"])
        keep("pathreel_process", wall)
        print(f"round {k + 1}/{rounds}: pathreel {best['pathreel_step']:.1f} µs/step, "
              f"MuJoCo {best['mujoco_step']:.1f}, PyBullet {best['pybullet_step']:.1f} (best so far)",
              file=sys.stderr)

    print(f"Husky closed-loop run, contact check every step, 1/240 s steps; best of {rounds} interleaved rounds")
    print(f"MuJoCo run: reached {mujoco['reached']}, {mujoco['time_s']:.2f} s, goal error "
          f"{mujoco['goal_error_m']:.3f} m, {mujoco['wall_contact_steps']} contact steps, "
          f"{mujoco['physics_steps']} steps")
    print(f"PyBullet run: reached {pybullet['reached']}, {pybullet['time_s']:.2f} s, goal error "
          f"{pybullet['goal_error_m']:.3f} m, {pybullet['wall_contact_steps']} contact steps, "
          f"{pybullet['physics_steps']} steps")
    print()
    print(f"{'':<16}{'µs/step':>10}{'process s':>12}")
    for name in ("pathreel", "mujoco", "pybullet"):
        label = {"pathreel": "pathreel", "mujoco": "MuJoCo 4.1.0", "pybullet": "PyBullet 3.2.7"}[name]
        print(f"{label:<16}{best[name + '_step']:>10.1f}{best[name + '_process']:>12.3f}")
    print()
    step_ratio = best["mujoco_step"] / best["pathreel_step"]
    print(f"per physics step: MuJoCo / pathreel = {step_ratio:.2f}× "
          f"(pathreel {'at least as fast' if step_ratio >= 1.0 else 'SLOWER'})")
    print(f"per physics step: PyBullet / pathreel = {best['pybullet_step'] / best['pathreel_step']:.1f}×")
    print(f"whole process: MuJoCo / pathreel = {best['mujoco_process'] / best['pathreel_process']:.2f}×")
    process_ratio = best["pybullet_process"] / best["pathreel_process"]
    print(f"whole process: PyBullet / pathreel = {process_ratio:.1f}×")


if __name__ == "__main__":
    main()
