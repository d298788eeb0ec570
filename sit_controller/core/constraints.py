"""State-constraint law (2), (8) in slack form, with the dynamic velocity bounds.

    x_lo = max(-dq_max, kappa (q_min - q)),   x_hi = min(dq_max, kappa (q_max - q))
    D = [-I; I],  b = [-x_lo - c; x_hi - c],  xi = D dq + sigma - b,  sigma = y (.) y >= 0
The y-law (8) written for sigma is sigma_dot = -beta xi + beta alpha D zeta - D zeta_dot. With
w = sigma + D zeta it integrates without zeta_dot: w_dot = -beta xi + beta alpha D zeta and
sigma = max(w - D zeta, 0); where the projection is active w is re-synced to D zeta.
"""
from __future__ import annotations

import math

import numpy as np


class ConstraintLaw:
    """Slack-form constraint law on (2, n) arrays: row 0 is the -I block of D, row 1 the +I block.

    `xi`, `sigma`, `b` are (2, n); `xi_flat` is the paper's stacked 2n vector; `xi_norm` is |xi|.
    """

    D_NORM = float(np.sqrt(2.0))   # spectral norm of D = [-I; I]

    def __init__(self, q_min_rad, q_max_rad, dq_max_rad_s, kappa, margin_c: float, alpha: float,
                 beta: float):
        n = len(q_min_rad)
        self.n = n
        self._d_sign = np.array([[-1.0], [1.0]])                     # D v = d_sign * v
        # b = min(dq_max, kappa (L - D q)) - c with L = [-q_min; q_max]
        self._limit_rad = np.stack([-np.asarray(q_min_rad, float), np.asarray(q_max_rad, float)])
        self._dq_max_rad_s = np.array(dq_max_rad_s, dtype=float)
        self.b = np.zeros((2, n))
        self.sigma = np.zeros((2, n))
        self.xi = np.zeros((2, n))
        self.xi_flat = self.xi.reshape(-1)
        self.w = np.zeros((2, n))
        self.w_dot = np.zeros((2, n))
        self.xi_norm = 0.0
        self.start_outside_margin = False
        self._d_zeta = np.zeros((2, n))
        self._d_dq = np.zeros((2, n))
        self._tmp = np.zeros((2, n))
        self.set_gains(kappa, margin_c, alpha, beta)

    def set_gains(self, kappa, margin_c: float, alpha: float, beta: float) -> None:
        """Retune kappa (1/s), c (rad/s), alpha and beta (1/s)."""
        self.kappa = np.array(kappa, dtype=float)
        self.margin_c, self.alpha, self.beta = float(margin_c), float(alpha), float(beta)
        self._beta_alpha = self.beta * self.alpha
        self._kappa_stacked = np.stack([self.kappa, self.kappa])
        self._dq_max_minus_c = np.stack([self._dq_max_rad_s, self._dq_max_rad_s]) - self.margin_c

    @property
    def x_lo(self) -> np.ndarray:
        """Lower dynamic velocity bound max(-dq_max, kappa (q_min - q)) (rad/s), of the last update."""
        return -(self.b[0] + self.margin_c)

    @property
    def x_hi(self) -> np.ndarray:
        """Upper dynamic velocity bound min(dq_max, kappa (q_max - q)) (rad/s), of the last update."""
        return self.b[1] + self.margin_c

    @property
    def projection_active(self) -> np.ndarray:
        """Where the slack sits at zero (the projection sigma = max(., 0) holds it there)."""
        return self.sigma == 0.0

    def _bounds(self, q: np.ndarray) -> None:
        """b = [-x_lo - c; x_hi - c] = min(dq_max - c, kappa (L - D q) - c)."""
        tmp = self._tmp
        np.multiply(self._d_sign, q, out=tmp)
        np.subtract(self._limit_rad, tmp, out=tmp)
        tmp *= self._kappa_stacked
        tmp -= self.margin_c
        np.minimum(self._dq_max_minus_c, tmp, out=self.b)

    def start(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray) -> None:
        """sigma(0) = max(b(0) - D dq(0), 0): xi(0) = 0 when the start is inside the margin."""
        self._bounds(q)
        np.multiply(self._d_sign, dq, out=self._d_dq)
        np.subtract(self.b, self._d_dq, out=self.sigma)
        self.start_outside_margin = bool(np.any(self.sigma < 0.0))
        np.maximum(self.sigma, 0.0, out=self.sigma)
        np.multiply(self._d_sign, zeta, out=self._d_zeta)
        np.add(self.sigma, self._d_zeta, out=self.w)
        self._update_xi()

    def update(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray, dt_s: float) -> None:
        """Advance w by dt_s with the last w_dot (explicit Euler), then compute sigma, xi and w_dot."""
        np.multiply(self.w_dot, dt_s, out=self._tmp)
        self.w += self._tmp
        self._bounds(q)
        np.multiply(self._d_sign, dq, out=self._d_dq)
        np.multiply(self._d_sign, zeta, out=self._d_zeta)
        np.subtract(self.w, self._d_zeta, out=self.sigma)
        np.maximum(self.sigma, 0.0, out=self.sigma)
        np.add(self.sigma, self._d_zeta, out=self.w)   # re-sync where projected (no-op elsewhere)
        self._update_xi()

    def _update_xi(self) -> None:
        """xi = D dq + sigma - b, |xi|, and w_dot = -beta xi + beta alpha D zeta."""
        np.add(self._d_dq, self.sigma, out=self.xi)
        self.xi -= self.b
        self.xi_norm = math.sqrt(self.xi_flat @ self.xi_flat)
        np.multiply(self._d_zeta, self._beta_alpha, out=self.w_dot)
        np.multiply(self.xi, self.beta, out=self._tmp)
        self.w_dot -= self._tmp
