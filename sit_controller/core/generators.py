"""Time-based generators (TBG): smooth quintics that vanish with slope and curvature at t = T.

With s = clip(t / T, 0, 1):
    h1(t) = 1 - 10 s^3 + 15 s^4 - 6 s^5          h1(0) = 1, h1'(0) = h1''(0) = 0
    h2(t) = T (s - 6 s^3 + 8 s^4 - 3 s^5)        h2(0) = 0, h2'(0) = 1, h2''(0) = 0
and h1 = h2 = 0 (with all derivatives) for t >= T. The filtered-error offset is
r(t) = h1(t) e(0) + h2(t) e_dot(0), so e - r starts at zero and r is gone by T.
"""
from __future__ import annotations

import numpy as np


def h1_h2(t_s, horizon_s):
    """Return (h1, h1', h1'', h2, h2', h2'') at t_s for horizon T (scalars or arrays, allocating)."""
    horizon_s = np.asarray(horizon_s, dtype=float)
    s = np.clip(np.asarray(t_s, dtype=float) / horizon_s, 0.0, 1.0)
    one_minus_s = 1.0 - s
    h1 = 1.0 - s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    h1_dot = -30.0 * s**2 * one_minus_s**2 / horizon_s
    h1_ddot = -60.0 * s * one_minus_s * (1.0 - 2.0 * s) / horizon_s**2
    h2 = horizon_s * s * one_minus_s**3 * (1.0 + 3.0 * s)
    h2_dot = one_minus_s**2 * (1.0 + 2.0 * s - 15.0 * s**2)
    h2_ddot = -12.0 * s * one_minus_s * (3.0 - 5.0 * s) / horizon_s
    return h1, h1_dot, h1_ddot, h2, h2_dot, h2_ddot


class TimeBasedGenerator:
    """r(t) = h1(t) e0 + h2(t) e_dot0 and r_dot(t), per component with its own horizon T_i (s).

    Preallocated: `evaluate` writes `r` and `r_dot` in place and allocates no arrays.
    """

    def __init__(self, horizon_s: np.ndarray):
        self.horizon_s = np.array(horizon_s, dtype=float)
        n = self.horizon_s.size
        self.e0 = np.zeros(n)
        self.e_dot0 = np.zeros(n)
        self.r = np.zeros(n)
        self.r_dot = np.zeros(n)
        self._s = np.zeros(n)
        self._a = np.zeros(n)
        self._b = np.zeros(n)

    def start(self, e0: np.ndarray, e_dot0: np.ndarray) -> None:
        """Latch the initial error e(0) and its rate e_dot(0) (the arming instant)."""
        self.e0[:] = e0
        self.e_dot0[:] = e_dot0

    def evaluate(self, t_since_start_s: float) -> None:
        """Fill r, r_dot at time t (s) since start."""
        s, a, b = self._s, self._a, self._b
        np.divide(t_since_start_s, self.horizon_s, out=s)
        np.clip(s, 0.0, 1.0, out=s)
        # 1 - s and the shared factors
        np.subtract(1.0, s, out=a)                       # a = 1 - s
        # h1 = 1 - s^3 (10 - 15 s + 6 s^2) = (1 - s)^3 (1 + 3 s + 6 s^2)
        np.multiply(s, 6.0, out=b)
        b += 3.0
        b *= s
        b += 1.0
        b *= a
        b *= a
        b *= a                                           # b = h1
        np.multiply(b, self.e0, out=self.r)
        # h1' = -30 s^2 (1 - s)^2 / T
        np.multiply(s, a, out=b)
        b *= b
        b *= -30.0
        b /= self.horizon_s                              # b = h1'
        np.multiply(b, self.e0, out=self.r_dot)
        # h2 = T s (1 - s)^3 (1 + 3 s)
        np.multiply(s, 3.0, out=b)
        b += 1.0
        b *= s
        b *= a
        b *= a
        b *= a
        b *= self.horizon_s                              # b = h2
        b *= self.e_dot0
        self.r += b
        # h2' = (1 - s)^2 (1 + 2 s - 15 s^2)
        np.multiply(s, -15.0, out=b)
        b += 2.0
        b *= s
        b += 1.0
        b *= a
        b *= a                                           # b = h2'
        b *= self.e_dot0
        self.r_dot += b
