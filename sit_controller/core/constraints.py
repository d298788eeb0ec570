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

    `xi`, `sigma`, `b`, `w`, `w_dot` are (2, n); `xi_flat` is the paper's stacked 2n vector;
    `xi_norm` is |xi|.

    Per tick the law is two small matrix products over stacked rows instead of ~15 vector
    operations (a numpy call costs ~1 us on 7 numbers; the arithmetic itself is negligible).
    With s = (-1, +1) the row signs of D (D v = s v) and L = [-q_min; q_max]:

        [v; b_raw] = M_in(dt) @ [w; w_dot; kappa q; kappa L_0 - c; kappa L_1 - c; zeta]
                     v = w + dt w_dot - s zeta,  b_raw = kappa (L - s q) - c
        sigma  = max(v, 0),   b = min(dq_max - c, b_raw)
        [xi; w; w_dot] = M_out @ [zeta; dq; b; sigma]:
                     xi = s dq + sigma - b,  w = sigma + s zeta (the re-sync; a no-op where
                     sigma = v),  w_dot = beta alpha s zeta - beta xi

    The rows live in one buffer so that each product reads and writes contiguous blocks:
        0-1 xi | 2-3 w | 4-5 w_dot | 6 kappa q | 7-8 kappa L - c | 9 zeta | 10 dq | 11-12 b | 13-14 sigma
    """

    D_NORM = float(np.sqrt(2.0))   # spectral norm of D = [-I; I]

    def __init__(self, q_min_rad, q_max_rad, dq_max_rad_s, kappa, margin_c: float, alpha: float,
                 beta: float):
        n = len(q_min_rad)
        self.n = n
        self._limit_rad = np.stack([-np.asarray(q_min_rad, float), np.asarray(q_max_rad, float)])
        self._dq_max_rad_s = np.array(dq_max_rad_s, dtype=float)
        rows = np.zeros((15, n))
        self._rows = rows
        self.xi, self.w, self.w_dot = rows[0:2], rows[2:4], rows[4:6]
        self._kappa_q, self._offsets = rows[6], rows[7:9]
        self._zeta, self._dq = rows[9], rows[10]
        self.b, self.sigma = rows[11:13], rows[13:15]
        self.xi_flat = rows[0:2].reshape(-1)                         # a view: the rows are contiguous
        self._in, self._in_out, self._out = rows[2:10], rows[9:15], rows[0:6]
        self._products = np.zeros((4, n))                            # v; b_raw
        self._v, self._b_raw = self._products[0:2], self._products[2:4]
        self._zeros = np.zeros((2, n))
        #                       w0   w1  wd0  wd1  kq   o0   o1  zeta
        self._m_in = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],      # v0 = w0 + dt wd0 + zeta
                               [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0],     # v1 = w1 + dt wd1 - zeta
                               [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0],      # b_raw0 = kappa q + o0
                               [0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0]])    # b_raw1 = -kappa q + o1
        self._dt_s = None
        self.xi_norm = 0.0
        self.start_outside_margin = False
        self.set_gains(kappa, margin_c, alpha, beta)

    def set_gains(self, kappa, margin_c: float, alpha: float, beta: float) -> None:
        """Retune kappa (1/s), c (rad/s), alpha and beta (1/s)."""
        self.kappa = np.array(kappa, dtype=float)
        self.margin_c, self.alpha, self.beta = float(margin_c), float(alpha), float(beta)
        ba, be = self.beta * self.alpha, self.beta
        np.subtract(self._limit_rad * self.kappa, self.margin_c, out=self._offsets)   # kappa L - c
        self._dq_max_minus_c = np.stack([self._dq_max_rad_s, self._dq_max_rad_s]) - self.margin_c
        #                       zeta   dq    b0    b1  sigma0 sigma1
        self._m_out = np.array([[0.0, -1.0, -1.0, 0.0, 1.0, 0.0],     # xi0
                                [0.0, 1.0, 0.0, -1.0, 0.0, 1.0],      # xi1
                                [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0],      # w0
                                [1.0, 0.0, 0.0, 0.0, 0.0, 1.0],       # w1
                                [-ba, be, be, 0.0, -be, 0.0],         # w_dot0 = -ba zeta - beta xi0
                                [ba, -be, 0.0, be, 0.0, -be]])        # w_dot1 = ba zeta - beta xi1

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

    def _inputs(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray, dt_s: float) -> None:
        """[v; b_raw] from the state and the measurement; b = min(dq_max - c, b_raw)."""
        np.multiply(self.kappa, q, out=self._kappa_q)
        self._dq[:] = dq
        self._zeta[:] = zeta
        if dt_s != self._dt_s:
            self._m_in[0, 2] = self._m_in[1, 3] = self._dt_s = dt_s
        np.dot(self._m_in, self._in, out=self._products)
        np.minimum(self._dq_max_minus_c, self._b_raw, out=self.b)

    def _outputs(self) -> None:
        """[xi; w; w_dot] from [zeta; dq; b; sigma], and |xi|."""
        np.dot(self._m_out, self._in_out, out=self._out)
        xi = self.xi_flat
        self.xi_norm = math.sqrt(np.dot(xi, xi))

    def start(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray) -> None:
        """sigma(0) = max(b(0) - D dq(0), 0): xi(0) = 0 when the start is inside the margin."""
        self._inputs(q, dq, zeta, 0.0)
        sigma = self.sigma
        sigma[0] = dq                              # b - D dq
        sigma[1] = -dq
        sigma += self.b
        self.start_outside_margin = bool(np.any(sigma < 0.0))
        np.maximum(sigma, 0.0, out=sigma)
        self._outputs()

    def update(self, q: np.ndarray, dq: np.ndarray, zeta: np.ndarray, dt_s: float) -> None:
        """Advance w by dt_s with the last w_dot (explicit Euler), then compute sigma, xi and w_dot."""
        self._inputs(q, dq, zeta, dt_s)
        np.maximum(self._v, self._zeros, out=self.sigma)
        self._outputs()
