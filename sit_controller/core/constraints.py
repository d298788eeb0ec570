"""State-constraint law (2), (8) in slack form, with the dynamic velocity bounds.

    x_lo = max(-dq_max, kappa (q_min - q)),   x_hi = min(dq_max, kappa (q_max - q))
    D = [-I; I],  b = [-x_lo - c; x_hi - c],  xi = D dq + sigma - b,  sigma = y (.) y >= 0
The y-law (8) written for sigma is sigma_dot = -beta xi + beta alpha D zeta - D zeta_dot. With
w = sigma + D zeta it integrates without zeta_dot: w_dot = -beta xi + beta alpha D zeta and
sigma = max(w - D zeta, 0); where the projection is active w is re-synced to D zeta.
"""
from __future__ import annotations

import numpy as np


class ConstraintLaw:
    """Slack-form constraint law; `xi` and `sigma` are (2n,), `xi_norm` is |xi|."""

    D_NORM = float(np.sqrt(2.0))   # spectral norm of D = [-I; I]

    def __init__(self, q_min_rad, q_max_rad, dq_max_rad_s, kappa, margin_c: float, alpha: float,
                 beta: float):
        n = len(q_min_rad)
        self.n = n
        self.q_min_rad = np.array(q_min_rad, dtype=float)
        self.q_max_rad = np.array(q_max_rad, dtype=float)
        self.dq_max_rad_s = np.array(dq_max_rad_s, dtype=float)
        self.set_gains(kappa, margin_c, alpha, beta)
        self.x_lo = np.zeros(n)
        self.x_hi = np.zeros(n)
        self.b = np.zeros(2 * n)
        self.sigma = np.zeros(2 * n)
        self.xi = np.zeros(2 * n)
        self.w = np.zeros(2 * n)
        self.w_dot = np.zeros(2 * n)
        self.xi_norm = 0.0
        self.projection_active = np.zeros(2 * n, dtype=bool)
        self.start_outside_margin = False
        self._d_zeta = np.zeros(2 * n)
        self._d_dq = np.zeros(2 * n)
        self._tmp = np.zeros(n)

    def set_gains(self, kappa, margin_c: float, alpha: float, beta: float) -> None:
        """Retune kappa (1/s), c (rad/s), alpha and beta (1/s)."""
        self.kappa = np.array(kappa, dtype=float)
        self.margin_c, self.alpha, self.beta = float(margin_c), float(alpha), float(beta)

    def _bounds(self, q: np.ndarray) -> None:
        """Dynamic velocity bounds x_lo, x_hi and the stacked right-hand side b."""
        n, tmp = self.n, self._tmp
        np.subtract(self.q_min_rad, q, out=tmp)
        tmp *= self.kappa
        np.maximum(-self.dq_max_rad_s, tmp, out=self.x_lo)
        np.subtract(self.q_max_rad, q, out=tmp)
        tmp *= self.kappa
        np.minimum(self.dq_max_rad_s, tmp, out=self.x_hi)
        np.negative(self.x_lo, out=self.b[:n])
        self.b[:n] -= self.margin_c
        np.subtract(self.x_hi, self.margin_c, out=self.b[n:])

    @staticmethod
    def _stack_d(v: np.ndarray, out: np.ndarray) -> None:
        n = v.size
        np.negative(v, out=out[:n])
        out[n:] = v

    def start(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray) -> None:
        """sigma(0) = max(b(0) - D dq(0), 0): xi(0) = 0 when the start is inside the margin."""
        self._bounds(q)
        self._stack_d(dq, self._d_dq)
        np.subtract(self.b, self._d_dq, out=self.sigma)
        self.start_outside_margin = bool(np.any(self.sigma < 0.0))
        np.maximum(self.sigma, 0.0, out=self.sigma)
        self._stack_d(zeta, self._d_zeta)
        np.add(self.sigma, self._d_zeta, out=self.w)
        self.w_dot[:] = 0.0
        self._update_xi()

    def update(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray, dt_s: float) -> None:
        """Advance w by dt_s with the last w_dot (explicit Euler), then compute sigma, xi and w_dot."""
        self.w += dt_s * self.w_dot
        self._bounds(q)
        self._stack_d(dq, self._d_dq)
        self._stack_d(zeta, self._d_zeta)
        np.subtract(self.w, self._d_zeta, out=self.sigma)
        np.less(self.sigma, 0.0, out=self.projection_active)
        np.maximum(self.sigma, 0.0, out=self.sigma)
        np.add(self.sigma, self._d_zeta, out=self.w)   # re-sync where projected (no-op elsewhere)
        self._update_xi()

    def _update_xi(self) -> None:
        np.add(self._d_dq, self.sigma, out=self.xi)
        self.xi -= self.b
        self.xi_norm = float(np.sqrt(self.xi @ self.xi))
        # w_dot = -beta xi + beta alpha D zeta
        np.multiply(self._d_zeta, self.alpha, out=self.w_dot)
        self.w_dot -= self.xi
        self.w_dot *= self.beta
