"""Input limits: the paper's saturation u = S(tau) tau, and the FR3's torque-rate limit."""
from __future__ import annotations

import math

import numpy as np

from sit_controller.core.jit import kernel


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
    masks `saturated` and `rate_limited` say which joints each clip changed on the last tick, and
    `saturated_any`, `rate_limited_any` whether any did.
    A non-finite tau_i (overflow on absurd inputs) is never passed on: +-inf clips to the limit,
    NaN is replaced by 0 and marked saturated, so u is always finite, bounded and rate-limited.
    """

    def __init__(self, tau_max_nm: np.ndarray, dtau_max_nm_s: np.ndarray, period_s: float):
        self.tau_max_nm = np.array(tau_max_nm, dtype=float)
        self.du_max_nm = np.array(dtau_max_nm_s, dtype=float) * period_s
        n = self.tau_max_nm.size
        self.u = np.zeros(n)
        self.saturated = np.zeros(n, dtype=bool)
        self.rate_limited = np.zeros(n, dtype=bool)
        self.saturated_any = self.rate_limited_any = False

    @property
    def u_prev(self) -> np.ndarray:
        """The command the next one is rate-limited against: the last u (the same buffer)."""
        return self.u

    def reset(self, u_prev: np.ndarray | None = None) -> None:
        """Forget history; the next command is rate-limited against u_prev (default zero)."""
        self.u[:] = 0.0 if u_prev is None else u_prev

    def apply(self, tau: np.ndarray) -> np.ndarray:
        """Limit tau and return u (an internal buffer, overwritten on the next call)."""
        self.saturated_any, self.rate_limited_any = limit_input(
            np.asarray(tau, dtype=float), self.tau_max_nm, self.du_max_nm, self.u, self.saturated, self.rate_limited)
        return self.u


@kernel
def limit_input(tau, tau_max_nm, du_max_nm, u, saturated, rate_limited):
    """In place, per joint i: c = clip(tau_i, -tau_max_i, tau_max_i) (NaN -> 0, marked saturated),
    u_i = clip(c, u_i - du_max_i, u_i + du_max_i) against the previous u_i; the masks say which acted.
    Returns (any saturated, any rate-limited)."""
    any_saturated = any_rate_limited = False
    for i in range(tau.size):
        value = tau[i]
        clipped = value
        if clipped > tau_max_nm[i]:
            clipped = tau_max_nm[i]
        elif clipped < -tau_max_nm[i]:
            clipped = -tau_max_nm[i]
        if math.isnan(clipped):
            clipped = 0.0
            saturated[i] = True
        else:
            saturated[i] = clipped != value
        lo, hi = u[i] - du_max_nm[i], u[i] + du_max_nm[i]
        limited = lo if clipped < lo else min(clipped, hi)
        rate_limited[i] = limited != clipped
        u[i] = limited
        any_saturated = any_saturated or saturated[i]
        any_rate_limited = any_rate_limited or rate_limited[i]
    return any_saturated, any_rate_limited
