"""Time-based generators (TBG): smooth quintics that vanish with slope and curvature at t = T.

With s = clip(t / T, 0, 1):
    h1(t) = 1 - 10 s^3 + 15 s^4 - 6 s^5          h1(0) = 1, h1'(0) = h1''(0) = 0
    h2(t) = T (s - 6 s^3 + 8 s^4 - 3 s^5)        h2(0) = 0, h2'(0) = 1, h2''(0) = 0
and h1 = h2 = 0 (with all derivatives) for t >= T. The filtered-error offset is
r(t) = h1(t) e(0) + h2(t) e_dot(0), so e - r starts at zero and r is gone by T.
"""
from __future__ import annotations

import numpy as np

from sit_controller.core.jit import kernel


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


class TimeBasedGenerator:
    """[r; r_dot](t) = [h1; h1'] e0 + [h2; h2'] e_dot0, per component with its own horizon T_i (s).

    Preallocated: `evaluate` writes `r` and `r_dot` (rows of `r_stacked`) in place with the compiled
    `tbg_offset` (the same polynomials as h1_h2) and allocates nothing.
    """

    def __init__(self, horizon_s: np.ndarray):
        self.horizon_s = np.array(horizon_s, dtype=float)
        n = self.horizon_s.size
        self.e0_stacked = np.zeros((2, n))         # rows e(0), e_dot(0)
        self.e0, self.e_dot0 = self.e0_stacked
        self.r_stacked = np.zeros((2, n))
        self.r, self.r_dot = self.r_stacked

    def start(self, e0: np.ndarray, e_dot0: np.ndarray) -> None:
        """Latch the initial error e(0) and its rate e_dot(0) (the arming instant)."""
        self.e0[:] = e0
        self.e_dot0[:] = e_dot0

    def evaluate(self, t_since_start_s: float) -> None:
        """Fill r, r_dot at time t (s) since start."""
        tbg_offset(t_since_start_s, self.horizon_s, self.e0_stacked, self.r_stacked)


_h_polynomials_compiled = kernel(_h_polynomials)


@kernel
def tbg_offset(t_s, horizon_s, e0_stacked, r_stacked):
    """In place, per component i with s = clip(t / T_i, 0, 1):
    r_i = h1 e0_i + h2 e_dot0_i,  r_dot_i = h1' e0_i + h2' e_dot0_i  (exactly 0 for t >= T_i)."""
    for i in range(horizon_s.size):
        horizon = horizon_s[i]
        s = min(max(t_s / horizon, 0.0), 1.0)
        h1, h1_dot, h2, h2_dot = _h_polynomials_compiled(s, horizon)
        e0, e_dot0 = e0_stacked[0, i], e0_stacked[1, i]
        r_stacked[0, i] = h1 * e0 + h2 * e_dot0
        r_stacked[1, i] = h1_dot * e0 + h2_dot * e_dot0
