"""Sampled-data stability of the law's damping loop under a time-varying gain (docs/theory.md, admissible set).

Near zeta = 0 the law on one mode of M^-1 G (eigenvalue mu, 1 / (kg m^2)) is a filtered PD with a
time-varying coefficient c(t) in [c_lo, c_max], c_lo = 4 rho / omega, plus the disturbance estimate d_hat,
an integrator of the same direction at the fixed gain omega_d c_0 (c_0 = c_lo). In ticks (dt = 1) with the
loop gain lambda = dt c mu, the command computed at tick k from the filtered state passes the rate limiter's
lag and acts over tick k + n (n ticks of delay), held (zero-order hold):

    s_k = v_f + kappa q_f,   e+ = e - w lambda_0 s_k,   a_k = -lambda_k s_k + e+,   kappa = K dt
    u_k = (1 - r) u_{k-1} + r a_k,   v+ = v + u_{k-n},   q+ = q + v + u_{k-n} / 2
    y_f = (1 - g) y_f + g y   for y = q, v,          g = 1 - exp(-2 pi f_c dt)  (1 when off)

(w = omega_d dt, lambda_0 = dt c_0 mu; e = dt^2 mu M-projected d_hat, updated before the torque uses it as
the law does; r the gain of the rate limiter's first-order lag, 1 when not modelled). The loop seen by the
varying gain is u = -lambda s through

    H(z)   = z^-n F_g(z) F_r(z) [1 / (z - 1) + kappa (z + 1) / (2 (z - 1)^2)],   F_g(z) = g z / (z - (1 - g))
    H_e(z) = H(z) / (1 + w lambda_0 z H(z) / (z - 1))          (the estimate's loop closed; H_e = H when off)

Discrete circle criterion: for every gain sequence lambda_k in [lambda_lo, lambda_hi], 0 < lambda_lo,
the loop is exponentially stable if the loop with the constant gain lambda_lo is (with the estimate) and
Re[(1 + lambda_hi H_e) / (1 + lambda_lo H_e)] > 0 on the unit circle. The real part is
1 + lambda_lo Re H_e + lambda_hi (Re H_e + lambda_lo |H_e|^2), affine in lambda_hi, and positive at
lambda_hi = lambda_lo (it is |1 + lambda_lo H_e|^2 there), so the admissible lambda_hi form an interval
[lambda_lo, L*] with L* = min over the frequencies where b = Re H_e + lambda_lo |H_e|^2 < 0 of
-(1 + lambda_lo Re H_e) / b (sector_top).
"""
from __future__ import annotations

import functools
import math

import numpy as np

# Frequencies the criterion is checked on: log-spaced near z = 1 (where H has its double pole), linear up to pi.
_THETA = np.unique(np.concatenate([np.geomspace(1e-9, 0.1, 2000), np.linspace(0.1, math.pi, 2000)]))
_LOOP_GAIN_SCAN = np.geomspace(1e-8, 4.0, 80)   # nominal loop gains scanned for the admissible interval
MODES_PER_OCTAVE = 4   # modes between the lightest and the heaviest checked at 2^(1/4) apart (both ends included)


def filter_gain(cutoff_hz: float, period_s: float) -> float:
    """g = 1 - exp(-2 pi f_c dt) of the law's low-pass y += g (x - y); 1 (no filter) when f_c = 0."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period_s) if cutoff_hz > 0.0 else 1.0


def loop_transfer(theta: np.ndarray, k_dt: float, gain: float, delay_ticks: int, limiter_gain: float = 1.0,
                  estimate_gain: float = 0.0) -> np.ndarray:
    """H_e(e^{j theta}) (module docstring) at the frequencies theta (rad per tick, 0 < theta <= pi): the
    measurement filter (gain) and the rate limiter's lag (limiter_gain) in series, and the estimate's loop
    closed at estimate_gain = w lambda_0 (0: off, H_e = H)."""
    z = np.exp(1j * np.asarray(theta))
    lags = gain * z / (z - (1.0 - gain)) * limiter_gain * z / (z - (1.0 - limiter_gain))
    h = z ** (-delay_ticks) * lags * (1.0 / (z - 1.0) + k_dt * (z + 1.0) / (2.0 * (z - 1.0) ** 2))
    return h if estimate_gain == 0.0 else h / (1.0 + estimate_gain * z * h / (z - 1.0))


def closed_loop_matrix(loop_gain: float, k_dt: float, gain: float, delay_ticks: int, limiter_gain: float = 1.0,
                       estimate_gain: float = 0.0) -> np.ndarray:
    """x+ = A x of the loop (module docstring) with the constant gain lambda = loop_gain; state
    x = [q, v, q_f(previous tick), v_f(previous tick), u_{k-1}, ..., u_{k-N}, e] with N = n (max(n, 1) when the
    limiter's lag is modelled, limiter_gain < 1) and e only when the estimate is on (estimate_gain = w lambda_0
    > 0)."""
    n = delay_ticks
    chain = n if limiter_gain == 1.0 else max(n, 1)
    estimate = estimate_gain > 0.0
    size = 4 + chain + int(estimate)
    eye = np.eye(size)
    b = 1.0 - gain
    s = np.zeros(size)                          # s_k = v_f + kappa q_f, filtered with this tick's q, v
    s[:4] = [k_dt * gain, gain, k_dt * b, b]
    e_next = eye[-1] - estimate_gain * s if estimate else np.zeros(size)
    command = -loop_gain * s + e_next           # a_k
    lagged = command if limiter_gain == 1.0 else (1.0 - limiter_gain) * eye[4] + limiter_gain * command
    applied = lagged if n == 0 else eye[3 + n]
    a = np.zeros((size, size))
    a[0] = eye[0] + eye[1] + 0.5 * applied
    a[1] = eye[1] + applied
    a[2] = b * eye[2] + gain * eye[0]
    a[3] = b * eye[3] + gain * eye[1]
    if chain:
        a[4] = lagged
        a[5:4 + chain] = eye[4:3 + chain]
    if estimate:
        a[-1] = e_next
    return a


def spectral_radius(loop_gain: float, k_dt: float, gain: float, delay_ticks: int, limiter_gain: float = 1.0,
                    estimate_gain: float = 0.0) -> float:
    """max |eig(closed_loop_matrix)|."""
    a = closed_loop_matrix(loop_gain, k_dt, gain, delay_ticks, limiter_gain, estimate_gain)
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def linear_loop_stable(loop_gain: float, k_dt: float, gain: float, delay_ticks: int, limiter_gain: float = 1.0,
                       estimate_gain: float = 0.0) -> bool:
    """Spectral radius of closed_loop_matrix < 1."""
    return spectral_radius(loop_gain, k_dt, gain, delay_ticks, limiter_gain, estimate_gain) < 1.0


def sector_top(h: np.ndarray, loop_gain_lo: float) -> float:
    """L* of the module docstring on the frequencies of h: the largest lambda_hi with
    Re[(1 + lambda_hi h) / (1 + lambda_lo h)] >= 0 there (inf when no frequency bounds it)."""
    re = np.real(h)
    slope = re + loop_gain_lo * np.abs(h) ** 2
    bounding = slope < 0.0
    if not np.any(bounding):
        return math.inf
    return float(np.min(-(1.0 + loop_gain_lo * re[bounding]) / slope[bounding]))


def circle_criterion_holds(loop_gain_lo: float, loop_gain_hi: float, k_dt: float, gain: float,
                           delay_ticks: int, limiter_gain: float = 1.0, estimate_rate: float = 0.0) -> bool:
    """The discrete circle criterion of the module docstring for gains in [loop_gain_lo, loop_gain_hi] on one mode,
    with the estimate at w = estimate_rate (omega_d dt) on the fixed lambda_0 = loop_gain_lo."""
    return loop_gain_hi < mode_gain_max(loop_gain_lo, k_dt, gain, delay_ticks, limiter_gain, estimate_rate) \
        and 0.0 < loop_gain_lo <= loop_gain_hi


@functools.lru_cache(maxsize=4096)
def mode_gain_max(loop_gain_lo: float, k_dt: float, gain: float, delay_ticks: int, limiter_gain: float = 1.0,
                  estimate_rate: float = 0.0) -> float:
    """L* on one mode whose nominal loop gain is loop_gain_lo (= lambda_0 of the estimate): sector_top of H_e;
    0 when the constant-gain loop (with the estimate) is unstable or loop_gain_lo <= 0."""
    estimate_gain = estimate_rate * loop_gain_lo
    if loop_gain_lo <= 0.0 or not linear_loop_stable(loop_gain_lo, k_dt, gain, delay_ticks, limiter_gain,
                                                     estimate_gain):
        return 0.0
    return sector_top(loop_transfer(_THETA, k_dt, gain, delay_ticks, limiter_gain, estimate_gain), loop_gain_lo)


def mode_scales(inertia_ratio_max: float, per_octave: int = MODES_PER_OCTAVE) -> np.ndarray:
    """s in [1 / inertia_ratio_max, 1], log-spaced per_octave to an octave, both ends included: the modes
    checked, s = mu / mu_max."""
    count = max(2, math.ceil(per_octave * math.log2(max(inertia_ratio_max, 1.0))) + 1)
    return np.geomspace(1.0, 1.0 / inertia_ratio_max, count) if inertia_ratio_max > 1.0 else np.ones(1)


def holds_for_every_mode(loop_gain_lo: float, loop_gain_hi: float, k_dt: float, gain: float, delay_ticks: int,
                         inertia_ratio_max: float, limiter_gain: float = 1.0, estimate_rate: float = 0.0) -> bool:
    """circle_criterion_holds for the sector scaled by s on every mode of mode_scales(inertia_ratio_max): the
    lightest mode has the loop gains given, heavier ones up to inertia_ratio_max times less."""
    return loop_gain_hi < loop_gain_max(loop_gain_lo, k_dt, gain, delay_ticks, inertia_ratio_max, limiter_gain,
                                        estimate_rate) and 0.0 < loop_gain_lo <= loop_gain_hi


@functools.lru_cache(maxsize=256)
def loop_gain_max(loop_gain_lo: float, k_dt: float, gain: float, delay_ticks: int,
                  inertia_ratio_max: float = 1.0, limiter_gain: float = 1.0, estimate_rate: float = 0.0) -> float:
    """L* in the lightest mode's units: the largest loop_gain_hi for which the circle criterion holds on every
    mode of mode_scales(inertia_ratio_max), min_s mode_gain_max(s loop_gain_lo) / s (each mode's coefficient
    c_max the same, its estimate on its own lambda_0); 0 when the constant-gain loop fails on one of them."""
    tops = [mode_gain_max(float(s * loop_gain_lo), k_dt, gain, delay_ticks, limiter_gain, estimate_rate) / s
            for s in mode_scales(inertia_ratio_max)]
    return float(min(tops))


def admissible_loop_gains(headroom: float, k_dt: float, gain: float, delay_ticks: int,
                          limiter_gain: float = 1.0) -> tuple[float, float]:
    """[l_min, l_max]: the nominal loop gains lambda_lo of one mode (no estimate) with mode_gain_max >= headroom
    lambda_lo. The set is an interval (checked on the scan): its low end is where a lightly damped heavy mode
    fails at low frequency (c_lo mu about 0.02 K), its high end set by the delay and the lags. Found on a log scan
    of _LOOP_GAIN_SCAN, each end then by bisection to 1e-4 relative; (0, 0) when it is empty."""
    def fits(loop_gain):
        return mode_gain_max(float(loop_gain), k_dt, gain, delay_ticks, limiter_gain) >= headroom * loop_gain
    inside = np.flatnonzero([fits(x) for x in _LOOP_GAIN_SCAN])
    if inside.size == 0:
        return 0.0, 0.0
    first, last = inside[0], inside[-1]
    if last - first + 1 != inside.size:
        raise ArithmeticError('the admissible nominal loop gains are not an interval')

    def edge(good, bad):
        while abs(bad - good) > 1e-4 * good:
            middle = math.sqrt(good * bad)
            good, bad = (middle, bad) if fits(middle) else (good, middle)
        return good
    low = edge(_LOOP_GAIN_SCAN[first], _LOOP_GAIN_SCAN[first - 1]) if first > 0 else 0.0
    high = edge(_LOOP_GAIN_SCAN[last], _LOOP_GAIN_SCAN[last + 1]) if last + 1 < _LOOP_GAIN_SCAN.size else math.inf
    return float(low), float(high)


def loop_gain_max_for_ratio(gain_ratio: float, k_dt: float, gain: float, delay_ticks: int,
                            limiter_gain: float = 1.0) -> float:
    """The largest L with the circle criterion holding for gains in [gain_ratio L, L] (one mode, no estimate):
    admissible_loop_gains' upper end at headroom 1 / gain_ratio, times that headroom."""
    return admissible_loop_gains(1.0 / gain_ratio, k_dt, gain, delay_ticks, limiter_gain)[1] / gain_ratio
