"""The article's heading follower, for the reference scripts (PyBullet, MuJoCo): one control tick
from the true pose to wheel surface speeds, with the waypoint switching and the goal test."""
import math

TREAD, V_MAX, V_CRUISE, K_OMEGA = 0.555, 1.0, 0.8, 2.0
GATE, R_SWITCH, GOAL_TOL = math.radians(30.0), 0.5, 0.1
PHYSICS_HZ, CONTROL_HZ, TIMEOUT_S, WHEEL_R = 240, 20, 120.0, 0.17775


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class Follower:
    """Steers at the next waypoint; `done` once within GOAL_TOL of the last."""

    def __init__(self, waypoints, tread=TREAD):
        self.wps, self.target, self.done, self.tread = waypoints, 1, False, tread

    def tick(self, x, y, yaw):
        """Wheel surface speeds (left, right) in m/s for the pose (x, y, yaw)."""
        wps, last = self.wps, len(self.wps) - 1
        radius = GOAL_TOL if self.target == last else R_SWITCH
        if math.hypot(wps[self.target][0] - x, wps[self.target][1] - y) < radius:
            if self.target == last:
                self.done = True
            else:
                self.target += 1
        if self.done:
            return 0.0, 0.0
        err = wrap(math.atan2(wps[self.target][1] - y, wps[self.target][0] - x) - yaw)
        w = K_OMEGA * err
        v = V_CRUISE if abs(err) < GATE else 0.0
        v_l, v_r = v - w * self.tread / 2, v + w * self.tread / 2
        m = max(abs(v_l), abs(v_r))
        if m > V_MAX:
            v_l, v_r = v_l * V_MAX / m, v_r * V_MAX / m
        return v_l, v_r

    def outcome(self, ticks, x, y, contact_steps):
        """The run's result, as the reference scripts print it."""
        return {
            "reached": self.done,
            "time_s": ticks / CONTROL_HZ,
            "goal_error_m": math.hypot(self.wps[-1][0] - x, self.wps[-1][1] - y),
            "wall_contact_steps": contact_steps,
        }
