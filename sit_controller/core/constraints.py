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

from sit_controller.core.jit import kernel

D_NORM = math.sqrt(2.0)   # spectral norm of D = [-I; I]


class ConstraintLaw:
    """Slack-form constraint law on (2, n) arrays: row 0 is the -I block of D, row 1 the +I block.

    `xi`, `sigma`, `b`, `w`, `w_dot` are (2, n) rows of one buffer; `xi_flat` is the paper's
    stacked 2n vector; `xi_norm` is |xi|. A tick is one compiled call (`constraint_tick`).
    """

    def __init__(self, q_min_rad, q_max_rad, dq_max_rad_s, kappa, margin_c: float, alpha: float,
                 beta: float):
        n = len(q_min_rad)
        self.n = n
        self.q_min_rad = np.array(q_min_rad, dtype=float)
        self.q_max_rad = np.array(q_max_rad, dtype=float)
        self.dq_max_rad_s = np.array(dq_max_rad_s, dtype=float)
        self.rows = np.zeros((10, n))
        self.xi, self.w, self.w_dot = self.rows[0:2], self.rows[2:4], self.rows[4:6]
        self.b, self.sigma = self.rows[6:8], self.rows[8:10]
        self.xi_flat = self.rows[0:2].reshape(-1)                    # a view: the rows are contiguous
        self.xi_norm = 0.0
        self.start_outside_margin = False
        self.set_gains(kappa, margin_c, alpha, beta)

    def set_gains(self, kappa, margin_c: float, alpha: float, beta: float) -> None:
        """Retune kappa (1/s), c (rad/s), alpha and beta (1/s)."""
        self.kappa = np.array(kappa, dtype=float)
        self.margin_c, self.alpha, self.beta = float(margin_c), float(alpha), float(beta)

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

    def _tick(self, q, dq, zeta, dt_s: float, starting: bool) -> None:
        self.xi_norm, outside = constraint_tick(q, dq, zeta, dt_s, starting, self.kappa, self.q_min_rad,
                                                self.q_max_rad, self.dq_max_rad_s, self.margin_c, self.alpha,
                                                self.beta, self.rows)
        if starting:
            self.start_outside_margin = outside

    def start(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray) -> None:
        """sigma(0) = max(b(0) - D dq(0), 0): xi(0) = 0 when the start is inside the margin."""
        self._tick(q, dq, zeta, 0.0, True)

    def update(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray, dt_s: float) -> None:
        """Advance w by dt_s with the last w_dot (explicit Euler), then compute sigma, xi and w_dot."""
        self._tick(q, dq, zeta, dt_s, False)


@kernel
def constraint_tick(q, dq, zeta, dt_s, starting, kappa, q_min, q_max, dq_max, c, alpha, beta, rows):
    """One tick of the law in place on rows = [xi; w; w_dot; b; sigma] (each (2, n), D = [-I; I],
    row signs s = (-1, +1)); returns (|xi|, whether sigma(0) had to be projected (start only)):

        b = min(dq_max - c, kappa [q - q_min; q_max - q] - c)
        sigma = max(b - s dq, 0)                     at the start
        sigma = max(w + dt w_dot - s zeta, 0)        on a tick (w_dot of the previous tick)
        xi = s dq + sigma - b,  w = sigma + s zeta,  w_dot = beta alpha s zeta - beta xi

    NaN inputs stay NaN (the input limiter turns them into a zero command)."""
    xi_sq, outside = 0.0, False
    for i in range(q.size):
        cap = dq_max[i] - c
        b0 = kappa[i] * (q[i] - q_min[i]) - c
        b1 = kappa[i] * (q_max[i] - q[i]) - c
        b0 = min(b0, cap)
        b1 = min(b1, cap)
        if starting:
            v0, v1 = b0 + dq[i], b1 - dq[i]
            outside = outside or v0 < 0.0 or v1 < 0.0
        else:
            v0 = rows[2, i] + dt_s * rows[4, i] + zeta[i]
            v1 = rows[3, i] + dt_s * rows[5, i] - zeta[i]
        sigma0 = max(v0, 0.0)
        sigma1 = max(v1, 0.0)
        xi0 = -dq[i] + sigma0 - b0
        xi1 = dq[i] + sigma1 - b1
        rows[0, i], rows[1, i] = xi0, xi1
        rows[2, i], rows[3, i] = sigma0 - zeta[i], sigma1 + zeta[i]
        rows[4, i] = -beta * (alpha * zeta[i] + xi0)
        rows[5, i] = beta * (alpha * zeta[i] - xi1)
        rows[6, i], rows[7, i] = b0, b1
        rows[8, i], rows[9, i] = sigma0, sigma1
        xi_sq += xi0 * xi0 + xi1 * xi1
    return math.sqrt(xi_sq), outside
