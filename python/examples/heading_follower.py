"""The article's heading follower written in Python: a controller for `Scenario.run`.

    import pathreel
    from heading_follower import HeadingFollower
    scenario = pathreel.Scenario.article()
    run = scenario.run(robot="husky", controller=HeadingFollower(scenario))

On the same scenario it gives the built-in follower's trace to the digit (python/tests checks
it on the ideal robot and the Husky).
"""

import math

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


class HeadingFollower:
    """The article's follower, as its formulas read: steer at one waypoint at a time with
    ω = k_omega × heading error, drive at v_cruise inside the angle gate, switch waypoints inside
    r_switch, stop inside the goal tolerance of the last, scale the wheels to v_max."""

    def __init__(self, scenario):
        self.p = tomllib.loads(scenario.to_toml())["control"]
        # The tread the run drives with: control.tread_m where set, else the robot's own.
        self.tread = scenario.tread_m

    def reset(self, plan):
        self.waypoints = plan.waypoints.tolist()
        self.target = 1

    def step(self, t, pose, plan):
        p = self.p
        x, y, yaw = pose
        last = len(self.waypoints) - 1
        tx, ty = self.waypoints[self.target]
        distance = math.hypot(tx - x, ty - y)
        if self.target == last:
            if distance < p["goal_tolerance_m"]:
                return None
        elif distance < p["r_switch_m"]:
            self.target += 1
        tx, ty = self.waypoints[self.target]
        error = (math.atan2(ty - y, tx - x) - yaw + math.pi) % math.tau - math.pi
        omega = p["k_omega"] * error
        v = p["v_cruise"] if abs(error) < math.radians(p["angle_gate_deg"]) else 0.0
        left, right = v - omega * self.tread / 2, v + omega * self.tread / 2
        largest = max(abs(left), abs(right))
        if largest > p["v_max"]:
            scale = p["v_max"] / largest
            left, right = left * scale, right * scale
        return left, right
