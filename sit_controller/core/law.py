"""The SIT control law (9) with the TBG filtered error (7), the constraint law (8) and input limits.

    e = x - x_r,  e_dot = J dq - x_r_dot,  eps = e - r(t),  zeta = eps_dot + K phi(eps)
    gamma = 4 max(1, |eps|, |eps_dot|, |eps| |eps_dot|)
    c = min(rho (gamma + |D| |xi|) / max(omega - |zeta|, f omega), c_max),   W = J^-1, |D| = sqrt(2)
    tau = -c G W zeta + d_hat + f,   u = rate_limit(clip(tau, -tau_max, tau_max))
    f <- f + clip(f_c tanh(dq_d / v_f) - f, -r_f dt, r_f dt)
    d_hat <- clip(d_hat - dt omega_d c_0 G W zeta, -d_max, d_max),   c_0 = 4 rho / omega
d_hat is the disturbance estimate (disturbance_estimate.rate omega_d, 0 = off): held on a joint whose
last command was clipped or rate-limited and on every joint while the barrier is breached
(conditional integration), zero at arming. f is the Coulomb friction feed-forward f_c tanh(dq_d / v_f)
(friction.coulomb_nm, v_f = FRICTION_SMOOTHING_RAD_S) at the reference's joint rate dq_d = W x_r_dot, followed
at no more than r_f = f_c / FEEDFORWARD_TRANSITION_S, zero at arming (docs/theory.md, smooth torques).
q and dq are first low-passed when filter.cutoff_hz > 0. The denominator is floored at f omega
(f = min_margin_fraction); a tick on the floor is a barrier breach (counted, never a NaN). c_max is
the sampled-data gain bound (gain_bounds.sampled_gain_max): the recovery from a breach (docs/theory.md).
K phi(eps) is K eps up to |eps| = a / K^2 and the braking curve past it (law_tick.braking_surface, a per row:
law_tick.row_braking of gains.braking_rad_s2), so a return from far off the path asks a speed the joints can
brake from (docs/theory.md, braking surface).
t = 0 of the generators is the arming instant.
A tick is one compiled call, law_table.law_tick_on_table on the controller's buffer table: sit_tick
after the task and reference are evaluated, or, for the joint-space task tracking a joint quintic,
joint_sit_tick with the low-pass, the task and the reference inside (a Python call costs several us
on the cold caches of a 1 kHz loop: docs/realtime.md).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sit_controller.core import law_table
from sit_controller.core.buffer_table import buffer_table
from sit_controller.core.config import ControllerConfig
from sit_controller.core.constraints import D_NORM, ConstraintLaw
from sit_controller.core.controller import TrackingController, build_joint_reference
from sit_controller.core.generators import TimeBasedGenerator
from sit_controller.core.input_bounds import braking_rad_s2, disturbance_max_nm
from sit_controller.core.jit import compiled_entry
from sit_controller.core.law_table import FILTER_GAIN, JOINT_QUINTIC, T_ARMED_S, T_PREV_S
from sit_controller.core.law_tick import (
    E_DOT,
    EPS,
    EPS_DOT,
    TAU,
    ZETA,
    E,
    braking_surface,
    feedforward_rate_nm_s,
    low_pass,
    params_dtype,
    row_braking,
    state_dtype,
)
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS
from sit_controller.core.references import QuinticJointReference
from sit_controller.core.task_space import build_task_and_reference
from sit_controller.core.tasks import JointSpaceTask


def horizons_per_component(config: ControllerConfig, task) -> np.ndarray:
    """Expand tbg.T_s (one value, or one per task) to one horizon per task component."""
    horizons = config.horizons_s
    sizes = getattr(task, 'task_sizes', (task.dim,))
    if horizons.size == 1:
        return np.full(task.dim, horizons[0])
    if horizons.size != len(sizes):
        raise ConfigError('tbg.T_s', horizons.tolist(), f'1 or {len(sizes)} values (one per task)')
    return np.repeat(horizons, sizes)


BARRIER_PARAMETERS = ('gains.omega', 'gains.K', 'barrier.min_margin_fraction')   # what draws the barrier


class SitController(TrackingController):
    """One `step(t, q, dq) -> u` per tick, preallocated; telemetry stays readable after each step.

    measured: the (2, n) float64 buffer [q; dq] (rad, rad/s) a tick reads (default: its own); a caller
    that updates it in place before each tick (the node's held state) steps with `tick(t_s)`."""

    def __init__(self, config: ControllerConfig, task=None, reference=None, measured: np.ndarray | None = None):
        n = len(config.joint_names)
        if task is None and config.parameters['task.space'] == 'task':
            task, reference = build_task_and_reference(config)
        self.task = task if task is not None else JointSpaceTask(n)
        self.reference = reference if reference is not None else build_joint_reference(config)
        if self.task.dim != n:
            raise ConfigError('task', self.task.dim, f'a task stack of total dimension {n}')
        self.params = np.zeros(1, dtype=params_dtype(n))
        self.state = np.zeros(1, dtype=state_dtype(n))
        self._scalars = np.zeros(law_table.SCALARS_SIZE)    # the tick's clock and switches (law_table)
        super().__init__(config, self.params, self.state)
        lim = config.limits
        self.tbg = TimeBasedGenerator(horizons_per_component(config, self.task))
        self.constraints = ConstraintLaw(lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s,
                                         config.gains.kappa, config.gains.margin_c,
                                         config.gains.alpha, config.gains.beta, self.params, self.state)
        self.K, self.joint_scale = self.params['K'][0], self.params['joint_scale'][0]
        self.state_filtered = np.zeros((2, n))        # rows q, dq after the measurement low-pass
        self._q_filtered, self._dq_filtered = self.state_filtered
        self.disturbance_estimate = self.state['d_hat'][0]   # d_hat (Nm), per joint
        self.friction_feedforward = self.state['feedforward'][0]   # f (Nm), per joint
        self._build_tick(n, measured)
        self._set_gains(config)
        # telemetry, overwritten every tick: rows of one buffer the compiled tick writes
        self._rows = self.state['rows'][0]
        self.e, self.e_dot, self.eps, self.eps_dot, self.zeta, self.tau = (
            self._rows[row] for row in (E, E_DOT, EPS, EPS_DOT, ZETA, TAU))
        self.zeta_norm = 0.0
        self.barrier_margin = config.gains.omega
        self.a_gain = 0.0
        self.gamma = 4.0
        self.in_breach = False
        self.breach_ticks = 0
        self.breach_events = 0
        self.gain_capped = False
        self.replans = 0

    def _build_tick(self, n: int, measured: np.ndarray | None) -> None:
        """The buffer table (law_table.LAW_BUFFERS) and its one compiled entry, law_tick_on_table."""
        self.measured = np.zeros((2, n)) if measured is None else measured
        if self.measured.shape != (2, n):
            raise ValueError(f'measured: a (2, {n}) buffer [q; dq], got shape {self.measured.shape}')
        self._q_measured, self._dq_measured = self.measured[0], self.measured[1]
        # a joint-space task with a quintic: the whole tick in the kernel (joint_sit_tick)
        quintic = self.reference if type(self.task) is JointSpaceTask and \
            type(self.reference) is QuinticJointReference else None
        self._joint_quintic = quintic is not None
        self._scalars[JOINT_QUINTIC] = self._joint_quintic
        self._scalars[law_table.W_IS_IDENTITY] = self.task.is_identity
        self._scalars[law_table.QUINTIC_DURATION_S] = quintic.duration_s if quintic is not None else 0.0
        self._buffers = buffer_table(law_table.LAW_BUFFERS, (
            self._scalars, self.measured, self.state_filtered, self.task.stacked,
            quintic.basis if quintic is not None else np.zeros((2, n)),     # (read by the joint quintic's tick only)
            self.reference.stacked, self.task.W, self.tbg.horizon_s, self.tbg.e0_stacked, self.tbg.r_stacked))
        self._table_arguments = (self._buffers.table, self.params, self.state)   # self._buffers: the arrays kept
        self._tick = compiled_entry(law_table.law_tick_on_table, 0.0, *self._table_arguments)

    @property
    def t_armed_s(self) -> float:
        """State time (s) of the arming: t = 0 of the generators."""
        return float(self._scalars[T_ARMED_S])

    @t_armed_s.setter
    def t_armed_s(self, t_s: float) -> None:
        self._scalars[T_ARMED_S] = t_s

    @property
    def t_prev_s(self) -> float:
        """State time (s) of the last tick: the next tick's dt is measured from it."""
        return float(self._scalars[T_PREV_S])

    @property
    def filter_gain(self) -> float:
        """g of the measurement low-pass y += g (x - y) (1: off)."""
        return float(self._scalars[FILTER_GAIN])

    def warm_up(self) -> None:
        """One tick of a scratch copy (not armed, this controller untouched), so that the compiled
        kernels of this configuration are loaded from numba's cache, or compiled, now rather than
        on the first real tick."""
        lim = self.config.limits
        q_mid = 0.5 * (lim.q_min_rad + lim.q_max_rad)
        SitController(self.config).step(0.0, q_mid, np.zeros_like(q_mid))

    def _set_gains(self, config: ControllerConfig) -> None:
        g = config.gains
        self.rho, self.omega = g.rho, g.omega
        self.min_margin = g.min_margin_fraction * g.omega
        self.gain_max = config.coefficient_max()
        record = self.params[0]
        record['K'], record['joint_scale'] = g.K, g.joint_scale
        record['rho'], record['omega'], record['min_margin'], record['gain_max'] = (
            g.rho, g.omega, self.min_margin, self.gain_max)
        rate = config.parameters['disturbance_estimate.rate']
        record['estimate_gain'] = rate * 4.0 * g.rho / g.omega
        record['estimate_max'] = disturbance_max_nm(config.parameters)
        record['coulomb_nm'] = config.parameters['friction.coulomb_nm']
        record['feedforward_step_nm'] = feedforward_rate_nm_s(record['coulomb_nm']) * config.control_period_s
        record['braking'] = braking_rad_s2(config.parameters)
        np.clip(self.disturbance_estimate, -record['estimate_max'], record['estimate_max'],
                out=self.disturbance_estimate)
        if rate == 0.0:
            self.disturbance_estimate[:] = 0.0
        cutoff_hz = config.parameters['filter.cutoff_hz']
        self._scalars[FILTER_GAIN] = (1.0 - math.exp(-2.0 * math.pi * cutoff_hz * config.control_period_s)
                                      if cutoff_hz else 1.0)
        self.constraints.set_gains(g.kappa, g.margin_c, g.alpha, g.beta)

    def _on_arm(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """The generators start at t_s from the measured state: e(0), e_dot(0) latched, eps(0) = 0."""
        self.state_filtered[0], self.state_filtered[1] = q, dq
        self.reference.evaluate(0.0)
        np.subtract(self.task.x, self.reference.x, out=self.e)
        np.subtract(self.task.x_dot, self.reference.x_dot, out=self.e_dot)
        self.tbg.start(self.e, self.e_dot)
        self._scalars[T_PREV_S] = t_s
        self.zeta[:] = 0.0
        self.disturbance_estimate[:] = 0.0
        self.friction_feedforward[:] = 0.0
        self.constraints.start(q, dq, self.zeta)
        self.in_breach = self.gain_capped = False

    def table_arguments(self) -> tuple | None:
        """(table, params, state): law_table.law_tick_on_table's arguments after t_s, fixed at construction,
        for a caller that runs the whole tick inside its own compiled call and then `record_outputs`;
        None unless the whole tick is in the kernel (a joint-space task tracking a joint quintic)."""
        return self._table_arguments if self._joint_quintic else None

    def step(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """One control tick at time t_s (s) from measured q (rad), dq (rad/s): returns u (Nm)."""
        np.copyto(self._q_measured, q)
        np.copyto(self._dq_measured, dq)
        return self.tick(t_s)

    def tick(self, t_s: float) -> np.ndarray:
        """One control tick at time t_s (s) on `measured` as it stands: returns u (Nm)."""
        if not self._joint_quintic:      # the task and reference evaluated here (Pinocchio), on the filtered state
            q, dq = self._q_measured, self._dq_measured
            if self.filter_gain < 1.0:
                low_pass(q, dq, self.filter_gain, self.state_filtered)
                q, dq = self._q_filtered, self._dq_filtered
            self._observe(t_s, q, dq)
        self.record_outputs(self._tick(t_s, *self._table_arguments))
        return self.limiter.u

    def record_outputs(self, out: Sequence) -> None:
        """law_tick_on_table's outputs into the telemetry attributes, the breach and recovery counts."""
        con, lim = self.constraints, self.limiter
        (self.zeta_norm, self.gamma, con.xi_norm, coefficient, breach, capped, lim.saturated_any,
         lim.rate_limited_any) = out
        if breach:
            self.breach_ticks += 1
            self.breach_events += not self.in_breach
        self.in_breach = breach
        self.replans += capped and not self.gain_capped
        self.gain_capped = capped
        self.barrier_margin = self.omega - self.zeta_norm
        self.a_gain = coefficient * self.zeta_norm / (self.gamma + D_NORM * con.xi_norm)
        self.ticks += 1

    def apply_parameters(self, changes: Mapping[str, Any]) -> None:
        """Retune live: all changes are validated together and applied at once, or none is.

        Read-only parameters are refused with ConfigError, and so is a change of the barrier
        (gains.omega, gains.K, barrier.min_margin_fraction) that leaves the present state outside it
        and closer to it than before: headroom = omega (1 - m) - |zeta| (zeta of this tick's eps,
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
                              f'a value that keeps the present state inside the barrier: |zeta| = '
                              f'|K phi(eps) + eps_dot| = {zeta_norm:.6g} must stay below omega '
                              f'(1 - barrier.min_margin_fraction) = {zeta_norm + headroom:.6g}')
        self.config = new_config
        self._set_gains(new_config)

    def _barrier_headroom(self, config: ControllerConfig) -> float:
        """omega (1 - m) - |zeta| with config's gains and this tick's eps, eps_dot (zeta on the braking surface at
        this tick's W): how far the present state is inside the barrier config draws (< 0: outside, a breach)."""
        g = config.gains
        braking = braking_rad_s2(config.parameters)
        zeta = [braking_surface(float(self.eps[i]), float(g.K[i]),
                                row_braking(i, self.task.W, braking, self.task.is_identity)) + float(self.eps_dot[i])
                for i in range(self.eps.size)]
        zeta_norm = float(np.linalg.norm(zeta))
        return g.omega * (1.0 - g.min_margin_fraction) - zeta_norm
