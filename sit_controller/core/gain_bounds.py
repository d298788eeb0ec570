"""Admissible gains of the sampled FR3 loop (docs/theory.md, admissible set): the cap c_max on the
law's coefficient c, derived by the circle criterion of core.stability for the filter and the rate limiter's
lag in series, the declared worst-case delay and the disturbance estimate in the loop, on every mode of M^-1 G
from the lightest (rotor floor) to the heaviest under the rated payload; the disturbance estimate's discrete
rate bound; and the checks `ControllerConfig.from_parameters` applies to a parameter set."""
from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from sit_controller.core import stability
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S, feedforward_rate_nm_s
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS
from sit_controller.models import JOINT_INERTIA_FLOOR_KG_M2, RATED_PAYLOAD_KG, rated_payload

EPS_SAMPLES_MIN = 10      # K_i dt <= 1 / EPS_SAMPLES_MIN: eps settles over at least 10 samples
SLACK_STEP_MAX = 1.0      # beta dt <= 1: the explicit Euler step of w is monotone
RATE_LIMIT_DELAY_TICKS = 1   # the torque-rate limiter counted as one more tick of delay (docs/theory.md)
RATE_LIMIT_CUTOFF_HZ = 100.0  # ... and as a first-order lag in series with the filter: a 1 Nm/tick ramp through
                              # a 1-2 Nm step lags like y += g (x - y) with g ~ 0.47 (docs/theory.md)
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


class DampingLoop(NamedTuple):
    """The sampled damping loop a parameter set makes (core.stability), in ticks."""

    loop_gain_lo: float    # dt c_lo mu_max: the lightest mode's nominal loop gain, c_lo = 4 rho / omega
    k_dt: float            # max_i K_i dt
    filter_gain: float     # g of the measurement low-pass (1: off)
    limiter_gain: float    # r of the rate limiter's first-order lag, in series with the filter
    delay_ticks: int       # limits.worst_case_delay_ticks + RATE_LIMIT_DELAY_TICKS
    mu_max: float          # max_i G_i / m_i (1 / (kg m^2)), m = JOINT_INERTIA_FLOOR_KG_M2: the lightest mode
    inertia_ratio: float   # mu_max m_G (heaviest_mode_inertia): the heaviest mode is this many times heavier
    estimate_rate: float   # omega_d dt (0: the estimate off)


def mode_inertia_ratio(joint_scale: Any) -> float:
    """mu_max m_G: from the lightest mode of M^-1 G (mu_max = max_i G_i / m_i, the rotor floor) to the heaviest
    (1 / m_G, heaviest_mode_inertia under the rated payload); at least 1."""
    scale = tuple(float(g) for g in np.asarray(joint_scale, dtype=float))
    mu_max = float(np.max(np.asarray(scale) / JOINT_INERTIA_FLOOR_KG_M2))
    return max(1.0, mu_max * heaviest_mode_inertia(scale))


def damping_loop(p: Mapping[str, Any], estimate_rate: float | None = None) -> DampingLoop:
    """The sampled damping loop the gains make (core.stability): the nominal loop gain dt c_lo mu_max, K_max dt,
    the filter.cutoff_hz gain and the RATE_LIMIT_CUTOFF_HZ lag in series, the delay
    limits.worst_case_delay_ticks + RATE_LIMIT_DELAY_TICKS, mu_max = max_i G_i / m_i, the modes down to the
    heaviest (mode_inertia_ratio), and omega_d dt (disturbance_estimate.rate, or estimate_rate 1/s when given)."""
    dt = p['control_period_s']
    mu_max = float(np.max(np.asarray(p['gains.joint_scale'], dtype=float) / JOINT_INERTIA_FLOOR_KG_M2))
    rate = p['disturbance_estimate.rate'] if estimate_rate is None else estimate_rate
    return DampingLoop(loop_gain_lo=dt * 4.0 * p['gains.rho'] / p['gains.omega'] * mu_max,
                       k_dt=float(np.max(p['gains.K'])) * dt,
                       filter_gain=stability.filter_gain(p['filter.cutoff_hz'], dt),
                       limiter_gain=stability.filter_gain(RATE_LIMIT_CUTOFF_HZ, dt),
                       delay_ticks=int(p['limits.worst_case_delay_ticks']) + RATE_LIMIT_DELAY_TICKS,
                       mu_max=mu_max, inertia_ratio=mode_inertia_ratio(p['gains.joint_scale']),
                       estimate_rate=float(rate) * dt)


def _loop_gain_max(loop: DampingLoop) -> float:
    return stability.loop_gain_max(loop.loop_gain_lo, loop.k_dt, loop.filter_gain, loop.delay_ticks,
                                   loop.inertia_ratio, loop.limiter_gain, loop.estimate_rate)


def sampled_gain_max(p: Mapping[str, Any]) -> float:
    """c_max = L* / (dt mu_max): L* = stability.loop_gain_max, the largest loop gain up to which the circle
    criterion holds for every coefficient in [4 rho / omega, c_max] on every mode of M^-1 G from the lightest
    (M >= diag(m), m = JOINT_INERTIA_FLOOR_KG_M2) to the heaviest under the rated payload, with the filter and the
    rate limiter's lag in series, the delay of damping_loop and the disturbance estimate (when on) in the loop."""
    loop = damping_loop(p)
    return _loop_gain_max(loop) / (p['control_period_s'] * loop.mu_max)


def _holds(loop: DampingLoop) -> bool:
    """The damping loop leaves the barrier its headroom: c_max >= BARRIER_HEADROOM_MIN c_lo on every mode."""
    return _loop_gain_max(loop) >= BARRIER_HEADROOM_MIN * loop.loop_gain_lo


def rho_bounds(p: Mapping[str, Any]) -> tuple[float, float]:
    """[rho_min, rho_max] with which the damping loop without the estimate leaves the barrier its headroom on
    every mode, the other gains as in p: the nominal loop gain of every mode, dt 4 rho / omega mu for mu in
    [mu_max / inertia_ratio, mu_max], inside stability.admissible_loop_gains (an interval [l_min, l_max]), i.e.
    rho in [l_min inertia_ratio, l_max] omega / (4 dt mu_max); (0, 0) when that is empty."""
    loop = damping_loop(p, 0.0)
    low, high = stability.admissible_loop_gains(BARRIER_HEADROOM_MIN, loop.k_dt, loop.filter_gain, loop.delay_ticks,
                                                loop.limiter_gain)
    to_rho = p['gains.omega'] / (4.0 * p['control_period_s'] * loop.mu_max)
    if low * loop.inertia_ratio > high:
        return 0.0, 0.0
    return low * loop.inertia_ratio * to_rho, high * to_rho


def _rate_bound(p: Mapping[str, Any], holds) -> float:
    """The largest omega_d (1/s) with holds(damping_loop(p, omega_d)): bracketed by doubling from 1 1/s, then
    bisection to 1e-4 relative (holds is taken to fail from its bound on); inf when it holds up to
    omega_d dt = 1."""
    rate_cap = 1.0 / p['control_period_s']
    low, high = 0.0, 1.0
    while holds(damping_loop(p, high)):
        if high >= rate_cap:
            return math.inf
        low, high = high, min(2.0 * high, rate_cap)
    while high - low > 1e-4 * high:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if holds(damping_loop(p, middle)) else (low, middle)
    return low


def estimate_rate_stable_max(p: Mapping[str, Any]) -> float:
    """The largest disturbance_estimate.rate omega_d (1/s) with which the discrete loop with the estimate, at the
    nominal coefficient c_0 = 4 rho / omega, is stable (stability.closed_loop_matrix, spectral radius < 1) on
    every mode from the lightest to the heaviest under the rated payload (stability.mode_scales), at the declared
    delay and the lags of damping_loop; 0 when the loop without the estimate is unstable."""
    def stable(loop):
        return all(stability.linear_loop_stable(float(s * loop.loop_gain_lo), loop.k_dt, loop.filter_gain,
                                                loop.delay_ticks, loop.limiter_gain,
                                                float(loop.estimate_rate * s * loop.loop_gain_lo))
                   for s in stability.mode_scales(loop.inertia_ratio))
    return _rate_bound(p, stable)


def estimate_rate_max(p: Mapping[str, Any]) -> float:
    """The largest disturbance_estimate.rate omega_d (1/s) the admissible set accepts with the other gains of p:
    the circle criterion with the estimate in the loop (stability.loop_transfer's H_e, its integrator at the fixed
    gain omega_d c_0) leaves the barrier its headroom on every mode, c_max >= BARRIER_HEADROOM_MIN c_0 (which
    includes the stability of estimate_rate_stable_max); 0 when the loop without the estimate already fails."""
    if not _holds(damping_loop(p, 0.0)):
        return 0.0
    return _rate_bound(p, _holds)


def _cutoff_min_hz(p: Mapping[str, Any]) -> float:
    """The lowest filter.cutoff_hz with which p's damping loop without the estimate is admissible (bisection to
    0.1 Hz)."""
    def admissible(cutoff_hz):
        return _holds(damping_loop({**p, 'filter.cutoff_hz': cutoff_hz}, 0.0))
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


def check_admissible_gains(p: Mapping[str, Any]) -> None:
    """The gains the admissible set accepts (docs/theory.md, admissible set): the linear sampled loop near zeta = 0
    satisfies the circle criterion with them; raises ConfigError naming the parameter, the value and the allowed
    range:
      K_i dt <= 1 / EPS_SAMPLES_MIN,   K_i <= sliding_gain_max,   beta dt <= SLACK_STEP_MAX,
      f_c,i / t_f <= FEEDFORWARD_RATE_SHARE_MAX dtau_max_i (check_feedforward_rate),
      check_damping_loop: sampled_gain_max >= BARRIER_HEADROOM_MIN 4 rho / omega on every mode, without and
      with the disturbance estimate in the loop."""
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
    """The damping loop leaves the barrier its headroom, sampled_gain_max >= BARRIER_HEADROOM_MIN 4 rho / omega on
    every mode (lightest to heaviest), first without the estimate, else ConfigError naming gains.rho and its
    range rho_bounds (or filter.cutoff_hz and its lowest value when no rho is left); then with the estimate in
    the loop, else ConfigError naming disturbance_estimate.rate and estimate_rate_max."""
    dt = p['control_period_s']
    loop = damping_loop(p, 0.0)
    declared = loop.delay_ticks - RATE_LIMIT_DELAY_TICKS
    k_max = loop.k_dt / dt
    heaviest = heaviest_mode_inertia(tuple(float(g) for g in p['gains.joint_scale']))
    if not _holds(loop):
        rho_min, rho_max = rho_bounds(p)
        rho_floor = SPECS['gains.rho'].low
        assert rho_floor is not None                     # the table bounds rho
        if rho_max < max(rho_min, rho_floor):   # the lags leave no rho: name the cutoff and its bound
            raise ConfigError('filter.cutoff_hz', p['filter.cutoff_hz'],
                              f'0 (off) or a value in [{_cutoff_min_hz(p):.4g}, 500] Hz with gains.rho = '
                              f'{p["gains.rho"]:g}, max gains.K = {k_max:g} and limits.worst_case_delay_ticks = '
                              f'{declared}: at {p["filter.cutoff_hz"]:g} Hz the filter\'s lag, in series with the '
                              f'rate limiter\'s, leaves no admissible rho (sampled-data bound, docs/theory.md)')
        raise ConfigError('gains.rho', p['gains.rho'],
                          f'rho >= {rho_min:.4g} and rho <= {rho_max:.4g} with gains.omega = {p["gains.omega"]:g}, '
                          f'max gains.K = {k_max:g}, filter.cutoff_hz = {p["filter.cutoff_hz"]:g} in series with '
                          f'the rate limiter\'s {RATE_LIMIT_CUTOFF_HZ:g} Hz lag, limits.worst_case_delay_ticks = '
                          f'{declared} and the modes of M^-1 G from max G_i / m_i = {loop.mu_max:.4g} 1/(kg m^2) to '
                          f'the heaviest under the rated payload (m = {heaviest:.3g} kg m^2): the circle criterion '
                          f'must leave the barrier {BARRIER_HEADROOM_MIN} times its nominal coefficient on every mode '
                          f'(c_max = {sampled_gain_max({**p, "disturbance_estimate.rate": 0.0}):.4g} against '
                          f'4 rho / omega = {4.0 * p["gains.rho"] / p["gains.omega"]:.4g} Nm s/rad; sampled-data '
                          f'bound, docs/theory.md)')
    rate = p['disturbance_estimate.rate']
    if rate > 0.0 and not _holds(damping_loop(p)):
        raise ConfigError('disturbance_estimate.rate', rate,
                          f'0 (off) or a value in (0, {estimate_rate_max(p):.4g}) 1/s with gains.rho = '
                          f'{p["gains.rho"]:g}, gains.omega = {p["gains.omega"]:g}, max gains.K = {k_max:g} and '
                          f'limits.worst_case_delay_ticks = {declared}: with the estimate in the discrete loop '
                          f'(stable on every mode up to {estimate_rate_stable_max(p):.4g} 1/s, the heaviest under '
                          f'the rated {RATED_PAYLOAD_KG:g} kg payload m = {heaviest:.3g} kg m^2) the circle '
                          f'criterion must leave the barrier {BARRIER_HEADROOM_MIN} times 4 rho / omega on every mode '
                          f'(docs/theory.md, disturbance estimate)')
