"""Time-based generators (TBG): smooth quintics that vanish with slope and curvature at t = T.

With s = clip(t / T, 0, 1):
    h1(t) = 1 - 10 s^3 + 15 s^4 - 6 s^5          h1(0) = 1, h1'(0) = h1''(0) = 0
    h2(t) = T (s - 6 s^3 + 8 s^4 - 3 s^5)        h2(0) = 0, h2'(0) = 1, h2''(0) = 0
and h1 = h2 = 0 (with all derivatives) for t >= T. The filtered-error offset is
r(t) = h1(t) e(0) + h2(t) e_dot(0), so e - r starts at zero and r is gone by T.
"""
from __future__ import annotations

import numpy as np


def _h_polynomials(s, horizon_s):
    """(h1, h1', h2, h2') for s = t / T already clipped to [0, 1] (floats or arrays)."""
    one_minus_s = 1.0 - s
    h1 = one_minus_s**3 * (1.0 + s * (3.0 + 6.0 * s))
    h1_dot = -30.0 * (s * one_minus_s) ** 2 / horizon_s
    h2 = horizon_s * s * one_minus_s**3 * (1.0 + 3.0 * s)
    h2_dot = one_minus_s**2 * (1.0 + s * (2.0 - 15.0 * s))
    return h1, h1_dot, h2, h2_dot


def h1_h2(t_s, horizon_s):
    """Return (h1, h1', h1'', h2, h2', h2'') at t_s for horizon T (scalars or arrays; allocates)."""
    horizon_s = np.asarray(horizon_s, dtype=float)
    s = np.clip(np.asarray(t_s, dtype=float) / horizon_s, 0.0, 1.0)
    h1, h1_dot, h2, h2_dot = _h_polynomials(s, horizon_s)
    h1_ddot = -60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / horizon_s**2
    h2_ddot = -12.0 * s * (1.0 - s) * (3.0 - 5.0 * s) / horizon_s
    return h1, h1_dot, h1_ddot, h2, h2_dot, h2_ddot


def _runs(values: np.ndarray) -> tuple[tuple[slice, float], ...]:
    """Maximal runs of equal consecutive values, as (slice, value)."""
    runs, start = [], 0
    for i in range(1, values.size + 1):
        if i == values.size or values[i] != values[start]:
            runs.append((slice(start, i), float(values[start])))
            start = i
    return tuple(runs)


class TimeBasedGenerator:
    """[r; r_dot](t) = [h1; h1'] e0 + [h2; h2'] e_dot0, per component with its own horizon T_i (s).

    Preallocated: `evaluate` writes `r` and `r_dot` (rows of `r_stacked`) in place, allocates no
    arrays, and does no work once every horizon has passed (r = r_dot = 0 from then on).
    """

    def __init__(self, horizon_s: np.ndarray):
        self.horizon_s = np.array(horizon_s, dtype=float)
        n = self.horizon_s.size
        self._runs = _runs(self.horizon_s)
        self._last_horizon_s = float(self.horizon_s.max())
        self._e0_stacked = np.zeros((2, n))        # rows e(0), e_dot(0)
        self.e0, self.e_dot0 = self._e0_stacked
        self._h_matrix = np.zeros((2, 2))          # [[h1, h2], [h1', h2']] when there is one horizon
        self.r_stacked = np.zeros((2, n))
        self.r, self.r_dot = self.r_stacked
        self._h1 = np.zeros((2, n))        # rows h1, h1'
        self._h2 = np.zeros((2, n))        # rows h2, h2'
        self._scratch = np.zeros((2, n))
        self._finished = False

    def start(self, e0: np.ndarray, e_dot0: np.ndarray) -> None:
        """Latch the initial error e(0) and its rate e_dot(0) (the arming instant)."""
        self.e0[:] = e0
        self.e_dot0[:] = e_dot0
        self._finished = False

    def evaluate(self, t_since_start_s: float) -> None:
        """Fill r, r_dot at time t (s) since start.

        One horizon (joint space, a single T): [r; r_dot] = [[h1, h2], [h1', h2']] @ [e0; e_dot0],
        one small product; several horizons: per-component h rows, then two products and a sum.
        """
        if self._finished:
            return
        if len(self._runs) == 1:
            horizon_s = self._runs[0][1]
            s = min(max(t_since_start_s / horizon_s, 0.0), 1.0)
            h = self._h_matrix
            h[0, 0], h[1, 0], h[0, 1], h[1, 1] = _h_polynomials(s, horizon_s)
            np.dot(h, self._e0_stacked, out=self.r_stacked)
            self._finished = t_since_start_s >= self._last_horizon_s
            return
        h1, h2 = self._h1, self._h2
        for run, horizon_s in self._runs:
            s = min(max(t_since_start_s / horizon_s, 0.0), 1.0)
            h1[0, run], h1[1, run], h2[0, run], h2[1, run] = _h_polynomials(s, horizon_s)
        np.multiply(h1, self.e0, out=self.r_stacked)
        np.multiply(h2, self.e_dot0, out=self._scratch)
        self.r_stacked += self._scratch
        self._finished = t_since_start_s >= self._last_horizon_s
