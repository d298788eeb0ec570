"""Admissible gains of the sampled FR3 loop (docs/theory.md, admissible set): the cap c_max on the
law's coefficient c, derived by the circle criterion of core.stability for the filter and the declared
worst-case delay, the disturbance estimate's rate bound under the rated payload, and the checks
`ControllerConfig.from_parameters` applies to a parameter set."""
from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core import stability
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S, feedforward_rate_nm_s
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS
from sit_controller.models import JOINT_INERTIA_FLOOR_KG_M2, RATED_PAYLOAD_KG, rated_payload

EPS_SAMPLES_MIN = 10      # K_i dt <= 1 / EPS_SAMPLES_MIN: eps settles over at least 10 samples
SLACK_STEP_MAX = 1.0      # beta dt <= 1: the explicit Euler step of w is monotone
INERTIA_RATIO_MAX = 1.0   # modes of M^-1 G checked: the lightest (rotor floor) one only (docs/theory.md)
RATE_LIMIT_DELAY_TICKS = 1   # the torque-rate limiter counted as one more tick of delay (docs/theory.md)
RATE_LIMIT_CUTOFF_HZ = 100.0  # ... and as a first-order lag no faster than this: a 1 Nm/tick ramp through a
                              # 1-2 Nm step lags like y += g (x - y) with g ~ 0.47 (docs/theory.md)
BARRIER_HEADROOM_MIN = 1.35  # c_max >= 1.35 c_lo: the barrier may raise the gain 35 % before the cap
SURFACE_PHASE_MARGIN_RAD = math.radians(50.0)   # of the sliding loop e_dot = -K e behind the reversal delay
INERTIA_POSTURES = rated_payload.POSTURES   # postures (uniform in the tight joint limits, seeded) bounding M(q)
INERTIA_POSTURE_SEED = rated_payload.POSTURE_SEED


def sliding_gain_max(period_s: float, tau_max_nm: np.ndarray, dtau_max_nm_s: np.ndarray, delay_ticks: int,
                     coulomb_nm: np.ndarray | float = 0.0) -> float:
    """K_max = (pi / 2 - SURFACE_PHASE_MARGIN_RAD) / tau_rev (1/s). While the input is clipped and rate-limited
    the law drives zeta -> 0 and slides on e_dot = -K e; a sign change of the torque reaches the joint only
    after tau_rev = 2 min_i tau_max_i / (dtau_max_i - r_f,i) (a full reversal at the rate the friction
    feed-forward leaves, r_f = f_c / t_f against it: 24.3 ms on the wrist) + (delay_ticks + 1) dt (the delay
    and the hold). The loop K e^{-s tau_rev} / s has the phase margin pi / 2 - K tau_rev. 0 when the
    feed-forward alone can take the whole rate (r_f,i >= dtau_max_i)."""
    feedback_rate = np.asarray(dtau_max_nm_s, dtype=float) - feedforward_rate_nm_s(
        np.broadcast_to(coulomb_nm, np.shape(tau_max_nm)))
    if np.any(feedback_rate <= 0.0):
        return 0.0
    reversal_s = 2.0 * float(np.min(np.asarray(tau_max_nm) / feedback_rate)) + (delay_ticks + 1) * period_s
    return (0.5 * math.pi - SURFACE_PHASE_MARGIN_RAD) / reversal_s


def damping_loop(p: Mapping[str, Any]) -> tuple[float, float, float, int, float]:
    """The sampled damping loop the gains make (core.stability): (nominal loop gain dt c_lo mu_max with
    c_lo = 4 rho / omega, K_max dt, the filter gain of the slower of filter.cutoff_hz and RATE_LIMIT_CUTOFF_HZ,
    delay in ticks = limits.worst_case_delay_ticks + RATE_LIMIT_DELAY_TICKS, mu_max = max_i G_i / m_i)."""
    dt = p['control_period_s']
    mu_max = float(np.max(p['gains.joint_scale'] / JOINT_INERTIA_FLOOR_KG_M2))
    loop_gain_lo = dt * 4.0 * p['gains.rho'] / p['gains.omega'] * mu_max
    gain = min(stability.filter_gain(p['filter.cutoff_hz'], dt), stability.filter_gain(RATE_LIMIT_CUTOFF_HZ, dt))
    return (loop_gain_lo, float(np.max(p['gains.K'])) * dt, gain,
            int(p['limits.worst_case_delay_ticks']) + RATE_LIMIT_DELAY_TICKS, mu_max)


def sampled_gain_max(p: Mapping[str, Any]) -> float:
    """c_max = L* / (dt mu_max): L* = stability.loop_gain_max, the largest loop gain up to which the circle
    criterion holds for every coefficient in [4 rho / omega, c_max] on the lightest mode of M^-1 G (M >= diag(m),
    m = JOINT_INERTIA_FLOOR_KG_M2), with the filter and the delay of damping_loop."""
    loop_gain_lo, k_dt, gain, delay, mu_max = damping_loop(p)
    loop_gain_max = stability.loop_gain_max(loop_gain_lo, k_dt, gain, delay, INERTIA_RATIO_MAX)
    return loop_gain_max / (p['control_period_s'] * mu_max)


def nominal_loop_gain_max(k_dt: float, gain: float, delay: int) -> float:
    """The largest nominal loop gain dt c_lo mu_max whose bound L* leaves BARRIER_HEADROOM_MIN: the
    circle criterion holds on [L, BARRIER_HEADROOM_MIN L] (stability.loop_gain_max_for_ratio)."""
    ratio = 1.0 / BARRIER_HEADROOM_MIN
    return stability.loop_gain_max_for_ratio(ratio, k_dt, gain, delay) * ratio


def _cutoff_min_hz(p: Mapping[str, Any]) -> float:
    """The lowest filter.cutoff_hz with which p's damping loop is admissible (bisection to 0.1 Hz)."""
    def admissible(cutoff_hz):
        loop_gain_lo, k_dt, gain, delay, _ = damping_loop({**p, 'filter.cutoff_hz': cutoff_hz})
        return stability.loop_gain_max(loop_gain_lo, k_dt, gain, delay) >= BARRIER_HEADROOM_MIN * loop_gain_lo
    cutoff_max_hz = SPECS['filter.cutoff_hz'].high
    assert cutoff_max_hz is not None                 # the table bounds the cutoff
    low, high = p['filter.cutoff_hz'], cutoff_max_hz
    while high - low > 0.1:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if admissible(middle) else (middle, high)
    return high


@functools.cache
def rated_payload_inertias() -> np.ndarray:
    """M(q) (kg m^2, shape (INERTIA_POSTURES, 7, 7)) of the model file with the rated payload at the flange
    (rated_payload.arm_model), at the postures of rated_payload.postures (uniform in the tight limits, seeded)."""
    import pinocchio
    model = rated_payload.arm_model()
    data = model.createData()
    inertias = np.empty((INERTIA_POSTURES, model.nv, model.nv))
    for k, q in enumerate(rated_payload.postures()):
        upper = pinocchio.crba(model, data, q)        # the upper triangle
        inertias[k] = np.triu(upper) + np.triu(upper, 1).T
    return inertias


@functools.lru_cache(maxsize=64)
def heaviest_mode_inertia(joint_scale: tuple[float, ...]) -> float:
    """m_G = max_q lambda_max(G^-1/2 M(q) G^-1/2) (kg m^2) over rated_payload_inertias: 1 / the smallest eigenvalue
    of M^-1 G, the heaviest mode of the law's joint damper c G (7.37 kg m^2 at the shipped G)."""
    scale = 1.0 / np.sqrt(np.asarray(joint_scale))
    return float(np.max(np.linalg.eigvalsh(rated_payload_inertias() * scale[:, None] * scale[None, :])))


def estimate_rate_max(p: Mapping[str, Any]) -> float:
    """The largest disturbance_estimate.rate omega_d with which every mode of the law near zeta = 0 is stable under
    the rated payload (docs/theory.md, disturbance estimate): a mode of inertia m with damping c_0 = 4 rho / omega,
    m s^3 + c_0 (s + K)(s + omega_d) = 0, is stable iff a = c_0 / m > K omega_d / (K + omega_d); with m = m_G
    (heaviest_mode_inertia) and K = max_i K_i (the right side grows with K) that is omega_d < a K / (K - a),
    any omega_d when K <= a (returns inf)."""
    damping_rate = 4.0 * p['gains.rho'] / p['gains.omega'] / heaviest_mode_inertia(
        tuple(float(g) for g in p['gains.joint_scale']))
    k = float(np.max(p['gains.K']))
    return math.inf if k <= damping_rate else damping_rate * k / (k - damping_rate)


def check_admissible_gains(p: Mapping[str, Any]) -> None:
    """The gains the sampled FR3 loop is proven stable with (docs/theory.md, admissible set); raises ConfigError
    naming the parameter, the value and the allowed range:
      K_i dt <= 1 / EPS_SAMPLES_MIN,   K_i <= sliding_gain_max,   beta dt <= SLACK_STEP_MAX,
      f_c,i / t_f <= FEEDFORWARD_RATE_SHARE_MAX dtau_max_i (check_feedforward_rate),
      sampled_gain_max >= BARRIER_HEADROOM_MIN 4 rho / omega: the circle criterion holds on
      [4 rho / omega, c_max] with that much room for the barrier, given K, the filter and the delay;
      disturbance_estimate.rate < estimate_rate_max (when on): stable under the rated payload."""
    dt = p['control_period_s']
    k_max = 1.0 / (EPS_SAMPLES_MIN * dt)
    for i in np.flatnonzero(p['gains.K'] > k_max):
        raise ConfigError(f'gains.K[{i}]', float(p['gains.K'][i]),
                          f'a value in [0.1, {k_max:g}] 1/s at control_period_s = {dt:g} (K dt <= 1/{EPS_SAMPLES_MIN})')
    delay = int(p['limits.worst_case_delay_ticks'])
    check_feedforward_rate(p)
    k_sliding = sliding_gain_max(dt, p['limits.tau_max_nm'], p['limits.dtau_max_nm_s'], delay,
                                 p['friction.coulomb_nm'])
    for i in np.flatnonzero(p['gains.K'] > k_sliding):
        raise ConfigError(f'gains.K[{i}]', float(p['gains.K'][i]),
                          f'a value in [0.1, {k_sliding:.4g}] 1/s with limits.worst_case_delay_ticks = {delay} and the '
                          f'torque / rate limits (less the friction feed-forward\'s rate): the sliding loop '
                          f'e_dot = -K e behind a torque reversal keeps '
                          f'{math.degrees(SURFACE_PHASE_MARGIN_RAD):g} deg of phase margin (docs/theory.md)')
    if p['gains.beta'] * dt > SLACK_STEP_MAX:
        raise ConfigError('gains.beta', p['gains.beta'],
                          f'a value in [0, {SLACK_STEP_MAX / dt:g}] 1/s at control_period_s = {dt:g} (beta dt <= 1)')
    check_damping_loop(p)
    rate = p['disturbance_estimate.rate']
    if rate > 0.0:
        rate_max = estimate_rate_max(p)
        if rate >= rate_max:
            raise ConfigError('disturbance_estimate.rate', rate,
                              f'0 (off) or a value in (0, {rate_max:.4g}) 1/s with gains.rho = {p["gains.rho"]:g}, '
                              f'gains.omega = {p["gains.omega"]:g}, max gains.K = {float(np.max(p["gains.K"])):g}: the '
                              f'heaviest mode with the rated {RATED_PAYLOAD_KG:g} kg payload (m = '
                              f'{heaviest_mode_inertia(tuple(float(g) for g in p["gains.joint_scale"])):.3g} kg m^2) '
                              f'needs 4 rho / omega / m > K omega_d / (K + omega_d) (docs/theory.md, disturbance '
                              f'estimate)')


FEEDFORWARD_RATE_SHARE_MAX = 0.1   # the friction feed-forward may take at most this share of the rate limit


def check_feedforward_rate(p: Mapping[str, Any]) -> None:
    """r_f,i = f_c,i / t_f <= FEEDFORWARD_RATE_SHARE_MAX dtau_max_i, else ConfigError naming friction.coulomb_nm[i]
    and its bound: the feed-forward's own rate leaves the feedback the rest of the robot's rate limit."""
    bound_nm = FEEDFORWARD_RATE_SHARE_MAX * np.asarray(p['limits.dtau_max_nm_s']) * FEEDFORWARD_TRANSITION_S
    for i in np.flatnonzero(np.asarray(p['friction.coulomb_nm']) > bound_nm):
        raise ConfigError(f'friction.coulomb_nm[{i}]', float(p['friction.coulomb_nm'][i]),
                          f'a value in [0, {bound_nm[i]:.4g}] Nm: the feed-forward moves at up to f_c / '
                          f'{FEEDFORWARD_TRANSITION_S:g} s and may take at most {FEEDFORWARD_RATE_SHARE_MAX:.0%} of '
                          f'limits.dtau_max_nm_s = {float(p["limits.dtau_max_nm_s"][i]):g} Nm/s (docs/theory.md, '
                          'smooth torques)')


def check_damping_loop(p: Mapping[str, Any]) -> None:
    """sampled_gain_max >= BARRIER_HEADROOM_MIN 4 rho / omega, else ConfigError naming gains.rho and its bound (or
    filter.cutoff_hz and its lowest value when its lag leaves no rho)."""
    dt = p['control_period_s']
    loop_gain_lo, k_dt, gain, delay, mu_max = damping_loop(p)   # delay: + RATE_LIMIT_DELAY_TICKS
    loop_gain_hi = stability.loop_gain_max(loop_gain_lo, k_dt, gain, delay, INERTIA_RATIO_MAX)
    if loop_gain_hi >= BARRIER_HEADROOM_MIN * loop_gain_lo:
        return
    omega = p['gains.omega']
    rho_max = nominal_loop_gain_max(k_dt, gain, delay) * omega / (4.0 * dt * mu_max)
    if rho_max < SPECS['gains.rho'].low:   # the filter's lag leaves no rho: name the cutoff and its bound
        cutoff_min_hz = _cutoff_min_hz(p)
        raise ConfigError('filter.cutoff_hz', p['filter.cutoff_hz'],
                          f'0 (off) or a value in [{cutoff_min_hz:.4g}, 500] Hz with gains.rho = {p["gains.rho"]:g}, '
                          f'max gains.K = {k_dt / dt:g} and limits.worst_case_delay_ticks = '
                          f'{delay - RATE_LIMIT_DELAY_TICKS}: at {p["filter.cutoff_hz"]:g} Hz the filter\'s lag '
                          'leaves no '
                          f'admissible rho (sampled-data bound, docs/theory.md)')
    raise ConfigError('gains.rho', p['gains.rho'],
                      f'rho <= {rho_max:.4g} with gains.omega = {omega:g}, max gains.K = {k_dt / dt:g}, '
                      f'filter.cutoff_hz = {p["filter.cutoff_hz"]:g}, max G_i / m_i = {mu_max:.4g} 1/(kg m^2) and '
                      f'limits.worst_case_delay_ticks = {delay - RATE_LIMIT_DELAY_TICKS}: the nominal loop gain '
                      'dt 4 rho / omega '
                      f'G_i / m_i = {loop_gain_lo:.3g} must leave the circle-criterion bound {loop_gain_hi:.3g} '
                      f'{BARRIER_HEADROOM_MIN} times above it (sampled-data bound, docs/theory.md)')
