"""Wall time of the Husky closed loop driven by the built-in heading follower and by the same
follower written in Python (examples/heading_follower.py), in one process, interleaved; best of
N rounds each, and the ratio.

usage: python bench_controller.py [ROUNDS]
"""

import sys
import time

import pathreel
from heading_follower import HeadingFollower


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    scenario = pathreel.Scenario.article()
    best = {"built-in": float("inf"), "python": float("inf")}
    for _ in range(rounds):
        for name in best:
            controller = HeadingFollower(scenario) if name == "python" else None
            started = time.perf_counter()
            run = scenario.run(robot="husky", mode="closed", controller=controller)
            best[name] = min(best[name], time.perf_counter() - started)
            assert run.metrics["reached"], run
    for name, seconds in best.items():
        print(f"{name:>9}: {seconds * 1000:.1f} ms (best of {rounds})")
    print(f"    ratio: {best['python'] / best['built-in']:.3f} (python / built-in)")


if __name__ == "__main__":
    main()
