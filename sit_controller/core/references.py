"""Reference trajectories x_r(t), x_r_dot(t), x_r_ddot(t), preallocated and evaluated in place."""
from __future__ import annotations

import numpy as np


def quintic_blend(t_s: float, duration_s: float) -> tuple[float, float, float]:
    """p(s) = 10 s^3 - 15 s^4 + 6 s^5, s = clip(t / D): returns (p, dp/dt, d2p/dt2)."""
    s = min(max(t_s / duration_s, 0.0), 1.0)
    p = s**3 * (10.0 + s * (-15.0 + 6.0 * s))
    dp = 30.0 * s**2 * (1.0 - s) ** 2 / duration_s
    ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration_s**2
    return p, dp, ddp


class QuinticJointReference:
    """x_r(t) = x0 + (x1 - x0) p(t / D): rest-to-rest quintic, holding x1 after D.

    `start` or `goal` may be None: the start is then the measured x at arming, the goal the start.
    """

    def __init__(self, start, goal, duration_s: float, dim: int):
        self._start_given = None if start is None else np.array(start, dtype=float)
        self._goal_given = None if goal is None else np.array(goal, dtype=float)
        self.duration_s = float(duration_s)
        self.start = np.zeros(dim)
        self.delta = np.zeros(dim)
        self.x = np.zeros(dim)
        self.x_dot = np.zeros(dim)
        self.x_ddot = np.zeros(dim)

    def arm(self, x_measured: np.ndarray) -> None:
        """Bind the trajectory at the arming instant (fills an unspecified start from x_measured)."""
        self.start[:] = x_measured if self._start_given is None else self._start_given
        goal = self.start if self._goal_given is None else self._goal_given
        np.subtract(goal, self.start, out=self.delta)

    def evaluate(self, t_s: float) -> None:
        """Fill x, x_dot, x_ddot at t_s seconds after arming."""
        p, dp, ddp = quintic_blend(t_s, self.duration_s)
        np.multiply(self.delta, p, out=self.x)
        self.x += self.start
        np.multiply(self.delta, dp, out=self.x_dot)
        np.multiply(self.delta, ddp, out=self.x_ddot)

    def extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """Componentwise min and max of x_r over the whole trajectory (a monotone blend: the ends)."""
        goal = self.start + self.delta
        return np.minimum(self.start, goal), np.maximum(self.start, goal)

    def peak_speed(self) -> np.ndarray:
        """max_t |x_r_dot|: the quintic peaks at s = 1/2 with 15/8 |delta| / D."""
        return 1.875 * np.abs(self.delta) / self.duration_s
