"""Random draws from the whole accepted set (docs/theory.md, admissible gains): every live gain in its table range
and inside the coupled checks (the damping loop's rho range, the estimate's rate bound, the input feasibility and
the disturbance authority in joint space), for the property search of `sit-sweep` (sampling: accepted_set) and
the tests' strategies. The rated disturbance (disturbance_estimate.max_nm), the limits and the references are the
base's: they are declarations of the robot and its task, not gains."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import (
    EPS_SAMPLES_MIN,
    FEEDFORWARD_RATE_SHARE_MAX,
    SLACK_STEP_MAX,
    estimate_rate_max,
    rho_bounds,
    sampled_gain_max,
    sliding_gain_max,
)
from sit_controller.core.input_bounds import barrier_room_nm, breach_coefficient, disturbance_max_nm
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS, coerced_parameters
from sit_controller.models import JOINT_INERTIA_FLOOR_KG_M2
from sit_controller.models.rated_payload import coulomb_friction_nm

CUTOFF_MIN_HZ = 80.0     # drawn cutoffs: with the rate limiter's lag in series, lower ones leave no rho at K ~ 25
OMEGA_MIN = 0.05         # drawn omegas (log-uniform from here): below, no G holds the rated disturbance
TASK_OMEGA_MAX = 4.0     # task space, where no authority check bounds omega: past a few, no rho is left
WINDOW_EDGE = 0.02       # drawn positions inside a window keep this share of it from either end
FIT_ROUNDS = 6           # G fitted to its window, then rho placed again, this often (each moves the other)
ATTEMPTS = 200           # draws before giving up (a base whose limits leave no accepted set)


def _table_range(name: str) -> tuple[float, float]:
    """[low, high] of a parameter the table bounds on both sides."""
    low, high = SPECS[name].low, SPECS[name].high
    assert low is not None and high is not None, name
    return float(low), float(high)


def _uniform(rng: np.random.Generator, name: str, high: float | None = None, size: int | None = None):
    low, top = _table_range(name)
    return rng.uniform(low, top if high is None else min(high, top), size)


def _independent_gains(rng: np.random.Generator, p: Mapping[str, Any]) -> dict[str, Any]:
    """The gains no coupled check ties to the others (each in its table range), the friction feed-forward within
    the model's friction and its rate bound, omega, K (joint space: K_i >= omega / reference margin) and the
    filter."""
    dt = p['control_period_s']
    ff_bound = FEEDFORWARD_RATE_SHARE_MAX * FEEDFORWARD_TRANSITION_S * np.asarray(p['limits.dtau_max_nm_s'])
    coulomb = rng.uniform(0.0, np.minimum(coulomb_friction_nm(), ff_bound))
    k_high = min(1.0 / (EPS_SAMPLES_MIN * dt),
                 sliding_gain_max(dt, p['limits.tau_max_nm'], p['limits.dtau_max_nm_s'],
                                  int(p['limits.worst_case_delay_ticks']), coulomb))
    joint = p['task.space'] == 'joint'
    omega_high = p['constraints.reference_margin_rad'] * k_high if joint else TASK_OMEGA_MAX
    omega = float(np.exp(rng.uniform(np.log(OMEGA_MIN), np.log(omega_high))))
    k_low = max(_table_range('gains.K')[0], omega / p['constraints.reference_margin_rad'] if joint else 0.0)
    return {
        'friction.coulomb_nm': coulomb.tolist(),
        'gains.omega': omega,
        'gains.K': rng.uniform(k_low, k_high, 7).tolist(),
        'gains.alpha': float(_uniform(rng, 'gains.alpha')),
        'gains.beta': float(_uniform(rng, 'gains.beta', SLACK_STEP_MAX / dt)),
        'barrier.min_margin_fraction': float(_uniform(rng, 'barrier.min_margin_fraction')),
        'constraints.kappa': _uniform(rng, 'constraints.kappa', size=7).tolist(),
        'constraints.margin_c': float(_uniform(rng, 'constraints.margin_c')),
        'filter.cutoff_hz': 0.0 if rng.random() < 0.25 else float(rng.uniform(CUTOFF_MIN_HZ, 500.0)),
    }


def _fit_joint_scale(p: dict[str, Any], positions: np.ndarray) -> list[float]:
    """G_i = mu m_i x_i (m_i the rotor floor, mu = max_i G_i / m_i kept) with x_i at `positions` (0..1) of its
    window: the breach damping min(c_lo / f, c_max) G_i >= tau_max_i / dq_max_i (check_breach_damping) and, in
    joint space, H_i = c_max G_i omega in [d_max_i, room_i], room_i = (1 - INPUT_MARGIN_FRACTION) tau_max_i -
    d_max_i (estimate on) - f_c,i (the disturbance authority and the input feasibility); x_i <= 1, with x = 1 on a
    joint whose window reaches it (else ConfigError: no shape fits)."""
    scale = np.asarray(p['gains.joint_scale'], dtype=float)
    mu_max = float(np.max(scale / JOINT_INERTIA_FLOOR_KG_M2))
    c_max = sampled_gain_max(p)
    at_top = mu_max * JOINT_INERTIA_FLOOR_KG_M2          # G_i at x_i = 1
    needed = np.asarray(p['limits.tau_max_nm']) / np.asarray(p['limits.dq_max_rad_s'])
    low, high = needed / (breach_coefficient(p, c_max) * at_top), np.ones(scale.size)
    if p['task.space'] == 'joint':
        held_at_top = c_max * at_top * p['gains.omega']
        low = np.maximum(low, disturbance_max_nm(p) / held_at_top)
        high = np.minimum(high, barrier_room_nm(p) / held_at_top)
    if np.any(low > high) or not np.any(high >= 1.0):
        raise ConfigError('gains.joint_scale', scale.tolist(), 'a shape inside the windows of the breach damping '
                          '(and in joint space the authority and the input check) at these gains')
    shares = low + positions * (high - low)
    top = np.flatnonzero(high >= 1.0)
    shares[top[np.argmax(positions[top])]] = 1.0
    bounds = SPECS['gains.joint_scale']
    return np.clip(at_top * shares, bounds.low, bounds.high).tolist()


def _coupled_gains(rng: np.random.Generator, p: dict[str, Any]) -> dict[str, Any]:
    """G (a level and a shape about the torque limits' ratio), rho inside its range for it, G fitted to its window
    and rho placed again, then the estimate off or at a share of its rate bound."""
    tau_max = np.asarray(p['limits.tau_max_nm'], dtype=float)
    bounds = SPECS['gains.joint_scale']
    level = np.exp(rng.uniform(np.log(0.1), np.log(10.0)))
    p['gains.joint_scale'] = np.clip(level * rng.uniform(0.25, 4.0, 7) * tau_max / tau_max.max(),
                                     bounds.low, bounds.high).tolist()
    positions = rng.uniform(WINDOW_EDGE, 1.0 - WINDOW_EDGE, 7)
    rho_share = rng.uniform(WINDOW_EDGE, 1.0 - WINDOW_EDGE)
    estimate_on = rng.random() < 0.5
    p['disturbance_estimate.rate'] = 1e-9 if estimate_on else 0.0     # on (counted in the windows) or off
    rho_low, rho_high = _table_range('gains.rho')
    for _ in range(FIT_ROUNDS):
        rho_min, rho_max = rho_bounds(p)
        p['gains.rho'] = float(np.clip(rho_min + rho_share * (rho_max - rho_min), rho_low, rho_high))
        p['gains.joint_scale'] = _fit_joint_scale(p, positions)
    if estimate_on:
        rate_max = min(estimate_rate_max({**p, 'disturbance_estimate.rate': 0.0}),
                       _table_range('disturbance_estimate.rate')[1])
        p['disturbance_estimate.rate'] = float(rng.uniform(WINDOW_EDGE, 1.0 - WINDOW_EDGE) * rate_max)
    return {name: p[name] for name in ('gains.joint_scale', 'gains.rho', 'disturbance_estimate.rate')}


def draw_accepted_gains(rng: np.random.Generator, base: Mapping[str, Any]) -> dict[str, Any]:
    """One draw of the live gains that ControllerConfig.from_parameters accepts on top of `base` (flat
    parameters), uniform in each gain's range or window given the ones drawn before it; a draw the checks refuse
    (the fits are iterated, not solved) is drawn again, at most ATTEMPTS times."""
    last: ConfigError | None = None
    for _ in range(ATTEMPTS):
        try:
            values = _independent_gains(rng, coerced_parameters(base))
            p = coerced_parameters({**base, **values})
            values.update(_coupled_gains(rng, p))
            ControllerConfig.from_parameters({**base, **values})
        except ConfigError as err:
            last = err
            continue
        return values
    raise ConfigError('accepted set', dict(base), f'a base that leaves accepted gains (last refusal: {last})')
