"""Input limits: the paper's saturation u = S(tau) tau, and the FR3's torque-rate limit."""
from __future__ import annotations

import numpy as np


def saturation_median_form(tau: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> np.ndarray:
    """u_i = S_i tau_i with S_i = med(u_min_i / tau_i, 1, u_max_i / tau_i) (reference form; allocates).

    For tau_i = 0 the product is 0 whatever S_i is. Equal to clip(tau, u_min, u_max).
    """
    tau = np.asarray(tau, dtype=float)
    safe = np.where(tau == 0.0, 1.0, tau)
    scale = np.median(np.stack([u_min / safe, np.ones_like(safe), u_max / safe]), axis=0)
    return np.where(tau == 0.0, 0.0, scale * tau)


class InputLimiter:
    """u = clip(clip(tau, -tau_max, tau_max), u_prev - du_max, u_prev + du_max), du_max = dtau_max * dt.

    The second clip is franka::limitRate's torque-rate limit against the last command sent; the
    masks `saturated` and `rate_limited` say which joints each clip changed on the last tick.
    A non-finite tau_i (overflow on absurd inputs) is never passed on: +-inf clips to the limit,
    NaN is replaced by 0 and marked saturated, so u is always finite, bounded and rate-limited.
    """

    def __init__(self, tau_max_nm: np.ndarray, dtau_max_nm_s: np.ndarray, period_s: float):
        self.tau_max_nm = np.array(tau_max_nm, dtype=float)
        self.du_max_nm = np.array(dtau_max_nm_s, dtype=float) * period_s
        n = self.tau_max_nm.size
        self.u = np.zeros(n)
        self.u_prev = np.zeros(n)
        self.saturated = np.zeros(n, dtype=bool)
        self.rate_limited = np.zeros(n, dtype=bool)
        self._lo = np.zeros(n)
        self._hi = np.zeros(n)
        self._clipped = np.zeros(n)

    def reset(self, u_prev: np.ndarray | None = None) -> None:
        """Forget history; the next command is rate-limited against u_prev (default zero)."""
        self.u_prev[:] = 0.0 if u_prev is None else u_prev
        self.u[:] = self.u_prev

    def apply(self, tau: np.ndarray) -> np.ndarray:
        """Limit tau and return u (an internal buffer, overwritten on the next call)."""
        np.clip(tau, -self.tau_max_nm, self.tau_max_nm, out=self._clipped)
        np.not_equal(self._clipped, tau, out=self.saturated)
        np.nan_to_num(self._clipped, copy=False, nan=0.0)
        np.subtract(self.u_prev, self.du_max_nm, out=self._lo)
        np.add(self.u_prev, self.du_max_nm, out=self._hi)
        np.clip(self._clipped, self._lo, self._hi, out=self.u)
        np.not_equal(self.u, self._clipped, out=self.rate_limited)
        self.u_prev[:] = self.u
        return self.u
