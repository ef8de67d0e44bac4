"""Three runs of the Husky side by side, one of them steered by a controller written here in a
dozen lines: turn to face the next waypoint, then drive at it. Plots a trace with matplotlib when it is installed, and renders
the clip (GIF and MP4) into OUT (default out/python).

usage: python three_runs.py [OUT]
"""

import math
import sys
from pathlib import Path

import pathreel


class TurnThenDrive:
    """Turn in place to face the next waypoint, then drive at it correcting the heading; a
    waypoint counts as passed within `switch` metres, the last as reached within `tolerance`."""

    def __init__(self, speed=0.8, gain=2.0, tread=0.555, switch=0.3, tolerance=0.1):
        self.speed, self.gain, self.tread = speed, gain, tread
        self.switch, self.tolerance = switch, tolerance

    def reset(self, plan):
        self.waypoints = plan.waypoints
        self.target = 1

    def step(self, t, pose, plan):
        x, y, yaw = pose
        tx, ty = self.waypoints[self.target]
        distance = math.hypot(tx - x, ty - y)
        last = self.target == len(self.waypoints) - 1
        if distance < (self.tolerance if last else self.switch):
            if last:
                return None
            self.target += 1
            tx, ty = self.waypoints[self.target]
        error = (math.atan2(ty - y, tx - x) - yaw + math.pi) % (2 * math.pi) - math.pi
        omega = max(-1.5, min(1.5, self.gain * error))
        v = self.speed if abs(error) < 0.1 else 0.0
        return v - omega * self.tread / 2, v + omega * self.tread / 2


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python")
    scenario = pathreel.Scenario.article()
    runs = [
        scenario.run(robot="husky", mode="open", label="open loop"),
        scenario.run(robot="husky", mode="closed", label="heading follower"),
        scenario.run(robot="husky", controller=TurnThenDrive(), label="python: turn, then drive"),
    ]
    for run in runs:
        m = run.metrics
        print(f"{run.label:>16}: reached {m['reached']}, {m['time_s']:.2f} s, "
              f"goal error {m['goal_error_m']:.3f} m, max deviation {m['max_deviation_m']:.3f} m")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out.mkdir(parents=True, exist_ok=True)
        figure, axes = plt.subplots(figsize=(5, 5))
        waypoints = runs[0].plan.waypoints
        axes.plot(waypoints[:, 0], waypoints[:, 1], color="orange", label="plan")
        for run in runs:
            axes.plot(run.trace["x"], run.trace["y"], label=run.label)
        axes.set_aspect("equal")
        axes.legend()
        figure.savefig(out / "trajectories.png", dpi=100)
        print(f"plot: {out / 'trajectories.png'}")
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
    comparison = pathreel.Comparison(runs)
    out.mkdir(parents=True, exist_ok=True)
    comparison.frame(30).save(out / "frame.png")
    print(f"frame: {out / 'frame.png'}")
    clip = comparison.render(out)
    print(f"clip: {clip['frames']} frames in {clip['seconds']:.1f} s: {clip.get('gif')} {clip.get('mp4') or ''}")


if __name__ == "__main__":
    main()
