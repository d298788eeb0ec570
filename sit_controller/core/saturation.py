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
        self._tau_min_nm = -self.tau_max_nm
        self._window = np.zeros((2, n))
        self._lo, self._hi = self._window
        self.u = np.zeros(n)
        self.saturated = np.zeros(n, dtype=bool)
        self.rate_limited = np.zeros(n, dtype=bool)
        self._clipped = np.zeros(n)

    @property
    def u_prev(self) -> np.ndarray:
        """The command the next one is rate-limited against: the last u (the same buffer)."""
        return self.u

    def reset(self, u_prev: np.ndarray | None = None) -> None:
        """Forget history; the next command is rate-limited against u_prev (default zero)."""
        self.u[:] = 0.0 if u_prev is None else u_prev

    def apply(self, tau: np.ndarray) -> np.ndarray:
        """Limit tau and return u (an internal buffer, overwritten on the next call)."""
        clipped = self._clipped
        np.minimum(tau, self.tau_max_nm, out=clipped)
        np.maximum(clipped, self._tau_min_nm, out=clipped)       # NaN propagates through both
        np.not_equal(clipped, tau, out=self.saturated)
        total = sum(clipped.tolist())                             # NaN anywhere -> NaN (clipped: no inf)
        if total != total:                                        # a NaN somewhere: rare path
            np.nan_to_num(clipped, copy=False, nan=0.0)
        np.subtract(self.u, self.du_max_nm, out=self._lo)        # window around the previous u
        np.add(self.u, self.du_max_nm, out=self._hi)
        np.maximum(clipped, self._lo, out=self.u)
        np.minimum(self.u, self._hi, out=self.u)
        np.not_equal(self.u, clipped, out=self.rate_limited)
        return self.u
