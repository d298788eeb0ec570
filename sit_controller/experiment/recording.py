"""A closed-loop run as arrays, one row per control tick: what the plots and the metrics read.

Filled by the in-process runner, by the ROS experiment and by the bag reader alike, so figures and
summaries are computed by one piece of code whatever produced the run.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from sit_controller.core.parameters import TASK_SIZES

# name -> per-tick width (0 = scalar); n = number of joints / task components
VECTOR_FIELDS = ('q', 'dq', 'u', 'tau', 'e', 'e_dot', 'x_ref')
# the SIT law's own terms of tau (Nm; NaN for a controller without them): d_hat and the friction feed-forward
LAW_TERM_FIELDS = {'d_hat': 'disturbance_estimate', 'feedforward': 'friction_feedforward'}
SCALAR_FIELDS = ('zeta_norm', 'barrier_margin', 'a_gain', 'xi_norm')
FLAG_FIELDS = ('saturated', 'rate_limited', 'breach')


@dataclasses.dataclass
class Recording:
    """Per-tick series (t_s relative to arming) plus the limits and gains they are judged against."""

    t_s: np.ndarray
    series: dict[str, np.ndarray]
    q_min_rad: np.ndarray
    q_max_rad: np.ndarray
    dq_max_rad_s: np.ndarray
    tau_max_nm: np.ndarray
    omega: float
    horizon_s: float
    eps_bound: float
    error_unit: str = 'rad'
    extras: dict[str, Any] = dataclasses.field(default_factory=dict)
    # task-space runs: task name -> (start, stop) columns of e / x_ref (empty in joint space)
    task_slices: dict[str, tuple[int, int]] = dataclasses.field(default_factory=dict)

    def task_columns(self, name: str, field: str = 'e') -> np.ndarray | None:
        """The columns of one task (e.g. 'position') of a vector series, or None if not a task-space run."""
        if name not in self.task_slices:
            return None
        start, stop = self.task_slices[name]
        return self.series[field][:, start:stop]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.series[name]


def task_slices_of(config) -> dict[str, tuple[int, int]]:
    """The (start, stop) columns of each task of a ControllerConfig's task stack (empty in joint space),
    from the parameters alone (the sizes of config.TASK_SIZES)."""
    p = config.parameters
    if p['task.space'] != 'task':
        return {}
    slices, start = {}, 0
    for name in p['task.stack']:
        size = len(p['task.joint_subset']) if TASK_SIZES[name] is None else TASK_SIZES[name]
        slices[name] = (start, start + size)
        start += size
    return slices


def recording_for(config, t_s: np.ndarray, series: dict[str, np.ndarray], **fields) -> Recording:
    """A Recording judged against a ControllerConfig: its limits, omega, longest horizon, Theorem-1
    bound and task columns (fields: extras)."""
    lim = config.limits
    slices = task_slices_of(config)
    return Recording(t_s=t_s, series=series, q_min_rad=lim.q_min_rad, q_max_rad=lim.q_max_rad,
                     dq_max_rad_s=lim.dq_max_rad_s, tau_max_nm=lim.tau_max_nm, omega=config.gains.omega,
                     horizon_s=float(config.horizons_s.max()), eps_bound=config.theorem_error_bound(),
                     error_unit='task' if slices else 'rad', task_slices=slices, **fields)


class RecordingBuffer:
    """Preallocated rows for `capacity` ticks; `record` copies one tick of a controller's telemetry."""

    def __init__(self, capacity: int, n: int):
        self.t_s = np.zeros(capacity)
        self.series = {name: np.full((capacity, n), np.nan) for name in (*VECTOR_FIELDS, *LAW_TERM_FIELDS)}
        self.series.update({name: np.full(capacity, np.nan) for name in SCALAR_FIELDS})
        self.series.update({name: np.zeros(capacity, dtype=bool) for name in FLAG_FIELDS})
        self.size = 0

    def record(self, t_s: float, q: np.ndarray, dq: np.ndarray, controller) -> None:
        """Append one tick: the measured state and the controller's telemetry attributes."""
        k, s = self.size, self.series
        self.t_s[k] = t_s
        s['q'][k] = q
        s['dq'][k] = dq
        s['u'][k] = controller.u
        s['tau'][k] = controller.tau
        s['e'][k] = controller.e
        s['e_dot'][k] = controller.e_dot
        s['x_ref'][k] = controller.reference.x
        for name, attribute in LAW_TERM_FIELDS.items():
            term = getattr(controller, attribute, None)
            if term is not None:
                s[name][k] = term
        s['zeta_norm'][k] = getattr(controller, 'zeta_norm', np.nan)
        s['barrier_margin'][k] = getattr(controller, 'barrier_margin', np.nan)
        s['a_gain'][k] = getattr(controller, 'a_gain', np.nan)
        constraints = getattr(controller, 'constraints', None)
        s['xi_norm'][k] = constraints.xi_norm if constraints is not None else np.nan
        s['saturated'][k] = controller.limiter.saturated_any
        s['rate_limited'][k] = controller.limiter.rate_limited_any
        s['breach'][k] = getattr(controller, 'in_breach', False)
        self.size = k + 1

    def trimmed(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The times (s) and series of the recorded ticks only."""
        return self.t_s[:self.size], {name: v[:self.size] for name, v in self.series.items()}


CABLE_TIGHT_THRESHOLD_N = 0.1   # a cable pulling harder than this is tight


def cable_summary(t_s: np.ndarray, tension_n: np.ndarray) -> dict[str, Any]:
    """Slack/tight facts of a suspended-load run from its per-tick cable tension (N)."""
    tight = tension_n > CABLE_TIGHT_THRESHOLD_N
    first = np.flatnonzero(tight)
    return {
        'cable_initially_slack': bool(not tight[0]) if tight.size else None,
        'cable_tight_time_s': float(t_s[first[0]]) if first.size else None,
        'cable_slack_to_tight_transitions': int(np.count_nonzero(tight[1:] & ~tight[:-1])),
        'cable_max_tension_n': float(tension_n.max()) if tension_n.size else 0.0,
    }
