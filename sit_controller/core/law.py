"""The SIT control law (9) with the TBG filtered error (7), the constraint law (8) and input limits.

    e = x - x_r,  e_dot = J dq - x_r_dot,  eps = e - r(t),  zeta = eps_dot + K eps
    gamma = 4 max(1, |eps|, |eps_dot|, |eps| |eps_dot|)
    tau = -rho (gamma + |D| |xi|) / (omega - |zeta|) * G W zeta,   W = J^-1, |D| = sqrt(2)
    u = rate_limit(clip(tau, -tau_max, tau_max))
The denominator is floored at min_margin_fraction * omega; a tick on the floor is a barrier
breach (counted, never a NaN). t = 0 of the generators is the arming instant.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core.config import SPECS, ConfigError, ControllerConfig, Limits
from sit_controller.core.constraints import D_NORM, ConstraintLaw, constraint_tick
from sit_controller.core.generators import TimeBasedGenerator, tbg_offset
from sit_controller.core.jit import kernel
from sit_controller.core.references import QuinticJointReference
from sit_controller.core.saturation import InputLimiter, limit_input
from sit_controller.core.task_space import build_task_and_reference, check_task_reference
from sit_controller.core.tasks import JointSpaceTask


def build_joint_reference(config: ControllerConfig) -> QuinticJointReference:
    """The joint reference described by the `reference.*` parameters."""
    p = config.parameters
    start = p['reference.start_rad'] if p['reference.start_rad'].size else None
    goal = p['reference.goal_rad'] if p['reference.goal_rad'].size and p['reference.type'] == 'quintic' else None
    return QuinticJointReference(start, goal, p['reference.duration_s'], len(config.joint_names))


def horizons_per_component(config: ControllerConfig, task) -> np.ndarray:
    """Expand tbg.T_s (one value, or one per task) to one horizon per task component."""
    horizons = config.horizons_s
    sizes = getattr(task, 'task_sizes', (task.dim,))
    if horizons.size == 1:
        return np.full(task.dim, horizons[0])
    if horizons.size != len(sizes):
        raise ConfigError('tbg.T_s', horizons.tolist(), f'1 or {len(sizes)} values (one per task)')
    return np.repeat(horizons, sizes)


def check_joint_reference(reference: QuinticJointReference, lim: Limits) -> None:
    """Assumption 2 for an armed joint quintic: positions inside the limits, peak speeds below dq_max."""
    lo, hi = reference.extremes()
    bad = np.flatnonzero((lo < lim.q_min_rad) | (hi > lim.q_max_rad))
    if bad.size:
        i = int(bad[0])
        raise ConfigError(f'reference (joint {i + 1})', [float(lo[i]), float(hi[i])],
                          f'positions inside [{lim.q_min_rad[i]}, {lim.q_max_rad[i]}] rad (Assumption 2)')
    speed = reference.peak_speed()
    bad = np.flatnonzero(speed > lim.dq_max_rad_s)
    if bad.size:
        i = int(bad[0])
        raise ConfigError('reference.duration_s', reference.duration_s,
                          f'a duration giving joint {i + 1} a peak speed below {lim.dq_max_rad_s[i]} rad/s '
                          f'(now {speed[i]:.3f}; Assumption 2)')


def bind_reference(task, reference, config: ControllerConfig, q: np.ndarray, dq: np.ndarray) -> None:
    """Evaluate the task at the arming state, bind the reference to it and check that the reference
    can be followed inside the limits (Assumption 2; raises ConfigError naming what cannot)."""
    task.evaluate(q, dq)
    reference.arm(task.x)
    if task.is_identity:
        check_joint_reference(reference, config.limits)
    else:
        check_task_reference(task, reference, q, config.limits, config.parameters['reference.check_horizon_s'])


BARRIER_PARAMETERS = ('gains.omega', 'gains.K', 'barrier.min_margin_fraction')   # what draws the barrier

class SitController:
    """One `step(t, q, dq) -> u` per tick, preallocated; telemetry stays readable after each step."""

    def __init__(self, config: ControllerConfig, task=None, reference=None):
        n = len(config.joint_names)
        self.config = config
        if task is None and config.parameters['task.space'] == 'task':
            task, reference = build_task_and_reference(config)
        self.task = task if task is not None else JointSpaceTask(n)
        self.reference = reference if reference is not None else build_joint_reference(config)
        if self.task.dim != n:
            raise ConfigError('task', self.task.dim, f'a task stack of total dimension {n}')
        lim = config.limits
        self.tbg = TimeBasedGenerator(horizons_per_component(config, self.task))
        self.constraints = ConstraintLaw(lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s,
                                         config.gains.kappa, config.gains.margin_c,
                                         config.gains.alpha, config.gains.beta)
        self.limiter = InputLimiter(lim.tau_max_nm, lim.dtau_max_nm_s, config.control_period_s)
        self._set_gains(config)
        self.armed = False
        self.t_armed_s = 0.0
        self._t_prev_s = 0.0
        # telemetry, overwritten every tick: rows of one buffer the compiled tick writes
        self._rows = np.zeros((6, n))
        self.e, self.e_dot, self.eps, self.eps_dot, self.zeta, self.tau = self._rows
        self.zeta_norm = 0.0
        self.barrier_margin = config.gains.omega
        self.a_gain = 0.0
        self.gamma = 4.0
        self.in_breach = False
        self.breach_ticks = 0
        self.breach_events = 0
        self.ticks = 0

    def warm_up(self) -> None:
        """One tick of a scratch copy (not armed, this controller untouched), so that the compiled
        kernels of this configuration are loaded from numba's cache, or compiled, now rather than
        on the first real tick."""
        lim = self.config.limits
        q_mid = 0.5 * (lim.q_min_rad + lim.q_max_rad)
        SitController(self.config).step(0.0, q_mid, np.zeros_like(q_mid))

    def _set_gains(self, config: ControllerConfig) -> None:
        g = config.gains
        self.K = g.K.copy()
        self.rho, self.omega = g.rho, g.omega
        self.joint_scale = g.joint_scale.copy()
        self.min_margin = g.min_margin_fraction * g.omega
        self.constraints.set_gains(g.kappa, g.margin_c, g.alpha, g.beta)

    @property
    def u(self) -> np.ndarray:
        """The last command (Nm), after saturation and rate limiting."""
        return self.limiter.u

    def arm(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Start the generators at t_s from the measured state: e(0), e_dot(0) latched, eps(0) = 0.

        Raises ConfigError if the reference cannot be followed inside the limits (Assumption 2).
        """
        bind_reference(self.task, self.reference, self.config, q, dq)
        self.reference.evaluate(0.0)
        np.subtract(self.task.x, self.reference.x, out=self.e)
        np.subtract(self.task.x_dot, self.reference.x_dot, out=self.e_dot)
        self.tbg.start(self.e, self.e_dot)
        self.t_armed_s = self._t_prev_s = float(t_s)
        self.zeta[:] = 0.0
        self.constraints.start(q, dq, self.zeta)
        self.in_breach = False
        self.armed = True

    def disarm(self) -> None:
        """Stop commanding; the limiter forgets its history (the next command starts from zero)."""
        self.armed = False
        self.limiter.reset()

    def step(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """One control tick at time t_s (s) from measured q (rad), dq (rad/s): returns u (Nm)."""
        t_rel = t_s - self.t_armed_s
        dt_s = max(t_s - self._t_prev_s, 0.0)
        self._t_prev_s = t_s
        task, tbg, con, lim = self.task, self.tbg, self.constraints, self.limiter
        task.evaluate(q, dq)
        self.reference.evaluate(t_rel)
        (self.zeta_norm, self.gamma, con.xi_norm, margin, breach, lim.saturated_any,
         lim.rate_limited_any) = sit_tick(
            t_rel, dt_s, q, dq, task.stacked, self.reference.stacked, task.W, task.is_identity,
            tbg.horizon_s, tbg.e0_stacked, tbg.r_stacked, self.K, self.joint_scale, self.rho, self.omega,
            self.min_margin, con.kappa, con.q_min_rad, con.q_max_rad, con.dq_max_rad_s, con.margin_c,
            con.alpha, con.beta, con.rows, self._rows, lim.tau_max_nm, lim.du_max_nm, lim.u, lim.saturated,
            lim.rate_limited)
        if breach:
            self.breach_ticks += 1
            self.breach_events += not self.in_breach
        self.in_breach = breach
        self.barrier_margin = self.omega - self.zeta_norm
        self.a_gain = self.rho * self.zeta_norm / margin
        self.ticks += 1
        return lim.u

    def apply_parameters(self, changes: Mapping[str, Any]) -> None:
        """Retune live: all changes are validated together and applied at once, or none is.

        Read-only parameters are refused with ConfigError, and so is a change of the barrier
        (gains.omega, gains.K, barrier.min_margin_fraction) that leaves the present state outside it
        and closer to it than before: headroom = omega (1 - m) - |K eps + eps_dot| (this tick's eps,
        eps_dot) < 0 and smaller than the present headroom. Other gains (e.g. gains.rho) change
        even while the barrier is breached: they do not move the state against it.
        """
        for name, value in changes.items():
            spec = SPECS.get(name)
            if spec is not None and spec.read_only:
                raise ConfigError(name, value, f'no live change ({spec.read_only_reason})')
        new_config = self.config.with_changes(changes)
        headroom = self._barrier_headroom(new_config)
        if self.armed and headroom < 0.0 and headroom < self._barrier_headroom(self.config):
            touched = [name for name in BARRIER_PARAMETERS if name in changes]
            zeta_norm = new_config.gains.omega * (1.0 - new_config.gains.min_margin_fraction) - headroom
            raise ConfigError(' + '.join(touched), changes[touched[0]] if len(touched) == 1 else
                              {name: changes[name] for name in touched},
                              f'a value that keeps the present state inside the barrier: |zeta| = |K eps + eps_dot| = '
                              f'{zeta_norm:.6g} must stay below omega (1 - barrier.min_margin_fraction) = '
                              f'{zeta_norm + headroom:.6g}')
        self.config = new_config
        self._set_gains(new_config)

    def _barrier_headroom(self, config: ControllerConfig) -> float:
        """omega (1 - m) - |K eps + eps_dot| with config's gains and this tick's eps, eps_dot: how far
        the present state is inside the barrier config draws (< 0: outside, a breach)."""
        g = config.gains
        zeta_norm = float(np.linalg.norm(g.K * self.eps + self.eps_dot))
        return g.omega * (1.0 - g.min_margin_fraction) - zeta_norm


@kernel
def sit_tick(t_rel_s, dt_s, q, dq, x_stacked, xr_stacked, W, w_is_identity, horizon_s, e0_stacked, r_stacked,
             K, joint_scale, rho, omega, min_margin, kappa, q_min, q_max, dq_max, margin_c, alpha, beta,
             constraint_rows, rows, tau_max_nm, du_max_nm, u, saturated, rate_limited):
    """One tick of the law (module docstring), in place; rows = [e; e_dot; eps; eps_dot; zeta; tau].
    Returns (|zeta|, gamma, |xi|, the barrier denominator used, whether it was floored (a breach),
    any joint saturated, any joint rate-limited)."""
    tbg_offset(t_rel_s, horizon_s, e0_stacked, r_stacked)
    n = q.size
    eps_sq = eps_dot_sq = zeta_sq = 0.0
    for i in range(n):
        e = x_stacked[0, i] - xr_stacked[0, i]
        e_dot = x_stacked[1, i] - xr_stacked[1, i]
        eps = e - r_stacked[0, i]
        eps_dot = e_dot - r_stacked[1, i]
        zeta = K[i] * eps + eps_dot
        rows[0, i], rows[1, i], rows[2, i], rows[3, i], rows[4, i] = e, e_dot, eps, eps_dot, zeta
        eps_sq += eps * eps
        eps_dot_sq += eps_dot * eps_dot
        zeta_sq += zeta * zeta
    zeta_row = rows[4]
    xi_norm, _ = constraint_tick(q, dq, zeta_row, dt_s, False, kappa, q_min, q_max, dq_max, margin_c,
                                 alpha, beta, constraint_rows)
    zeta_norm = math.sqrt(zeta_sq)
    margin = omega - zeta_norm
    breach = margin < min_margin
    if breach:
        margin = min_margin
    eps_norm, eps_dot_norm = math.sqrt(eps_sq), math.sqrt(eps_dot_sq)
    gamma = 4.0 * max(1.0, eps_norm, eps_dot_norm, eps_norm * eps_dot_norm)
    coefficient = rho * (gamma + D_NORM * xi_norm) / margin
    for i in range(n):
        if w_is_identity:
            w_zeta = zeta_row[i]
        else:
            w_zeta = 0.0
            for j in range(n):
                w_zeta += W[i, j] * zeta_row[j]
        rows[5, i] = -coefficient * (joint_scale[i] * w_zeta)
    any_saturated, any_rate_limited = limit_input(rows[5], tau_max_nm, du_max_nm, u, saturated, rate_limited)
    return zeta_norm, gamma, xi_norm, margin, breach, any_saturated, any_rate_limited
