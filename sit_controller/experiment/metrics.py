"""Summary figures of a run (the keys of summary.json), computed from a Recording."""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from sit_controller.experiment.recording import Recording


def settle_time_of(t_s: np.ndarray, inside: np.ndarray) -> float | None:
    """First time after which `inside` (per tick) holds for the rest of the run (None: never)."""
    outside = np.flatnonzero(~inside)
    if outside.size == 0:
        return float(t_s[0]) if t_s.size else None
    if outside[-1] + 1 >= t_s.size:
        return None
    return float(t_s[outside[-1] + 1])


def settle_time_s(t_s: np.ndarray, error_norm: np.ndarray, tolerance: float) -> float | None:
    """First time after which |e| stays below tolerance for the rest of the run (None: never)."""
    return settle_time_of(t_s, error_norm < tolerance)


def _max_or_zero(values: np.ndarray) -> float:
    return float(np.max(values)) if values.size else 0.0


TASK_UNITS = {'position': 'm', 'posture': '1', 'joints': 'rad'}   # unit of each task's error


def task_error_norms(rec: Recording) -> dict[str, np.ndarray]:
    """|e_k| per tick of each task k in its own unit: position (m), posture |[r31, r32]| (1), joints
    (rad); a joint-space run is the one task 'joints' (all joints)."""
    slices = rec.task_slices or {'joints': (0, rec.series['e'].shape[1])}
    return {name: np.linalg.norm(rec.series['e'][:, start:stop], axis=1) for name, (start, stop) in slices.items()}


def tolerance_per_task(rec: Recording, tolerance: float | Mapping[str, float]) -> dict[str, float]:
    """{task: tolerance}: one number for every task (each in its own unit), or the given mapping,
    which must name every task of the run."""
    names = rec.task_slices or {'joints': None}
    if not isinstance(tolerance, Mapping):
        return {name: float(tolerance) for name in names}
    missing = [name for name in names if name not in tolerance]
    if missing:
        raise ValueError(f'no tolerance for the task(s) {missing} (given: {sorted(tolerance)})')
    return {name: float(tolerance[name]) for name in names}


def within_tolerance(rec: Recording, tolerance: float | Mapping[str, float]) -> np.ndarray:
    """Per tick: every task's error below its tolerance (|e_k| < tol_k for all k)."""
    tolerances = tolerance_per_task(rec, tolerance)
    inside = np.ones(rec.t_s.size, dtype=bool)
    for name, norm in task_error_norms(rec).items():
        inside &= norm < tolerances[name]
    return inside


def settle_per_task(rec: Recording, tolerance: float | Mapping[str, float]) -> dict[str, float | None]:
    """The settle time of each task against its own tolerance (None: never)."""
    tolerances = tolerance_per_task(rec, tolerance)
    return {name: settle_time_s(rec.t_s, norm, tolerances[name]) for name, norm in task_error_norms(rec).items()}


def summarize(rec: Recording, *, scenario: str, controller: str, tolerance: float | Mapping[str, float],
              wall_time_s: float, period_s: float = 0.001) -> dict:
    """The summary keys of the foundation issue (stable), plus a few more.

    settle_time_s is the last of the per-task settle times (settle_time_s_per_task, each task against
    its own tolerance in its own unit; None if any task never settles); max_err_after_T and
    err_norm_at_T / rms_err_after_T stay the norm of the whole stacked error (mixed units in task
    space: max_err_after_T_per_task is the per-unit figure)."""
    t, s = rec.t_s, rec.series
    error_norm = np.linalg.norm(s['e'], axis=1)
    after = t >= rec.horizon_s
    q, dq, u = s['q'], s['dq'], s['u']
    pos_violation = np.maximum(np.maximum(rec.q_min_rad - q, q - rec.q_max_rad), 0.0)
    vel_violation = np.maximum(np.abs(dq) - rec.dq_max_rad_s, 0.0)
    zeta = s['zeta_norm']
    settle = settle_per_task(rec, tolerance)
    never = any(value is None for value in settle.values())
    max_after_per_task = {name: _max_or_zero(norm[after]) for name, norm in task_error_norms(rec).items()}
    summary = {
        'scenario': scenario,
        'controller': controller,
        'T_s': rec.horizon_s,
        'tolerance': dict(tolerance) if isinstance(tolerance, Mapping) else tolerance,
        'settle_time_s': None if never else max(settle.values()),
        'max_err_after_T': _max_or_zero(error_norm[after]),
        'eps_bound': rec.eps_bound,
        'max_pos_violation_rad': float(pos_violation.max()),
        'max_vel_violation_rad_s': float(vel_violation.max()),
        'max_torque_ratio': float(np.max(np.abs(u) / rec.tau_max_nm)),
        'max_torque_rate_nm_s': peak_rate(u, period_s),
        'saturation_fraction_after_T': float(s['saturated'][after].mean()) if after.any() else 0.0,
        'rate_limited_fraction_after_T': float(s['rate_limited'][after].mean()) if after.any() else 0.0,
        'rate_limited_fraction_before_T': float(s['rate_limited'][~after].mean()) if (~after).any() else 0.0,
        'barrier_breaches': int(s['breach'].sum()),
        'zeta_max_over_omega': float(np.nanmax(zeta) / rec.omega) if np.isfinite(zeta).any() else None,
        'sim_time_s': float(t[-1] - t[0] + period_s) if t.size else 0.0,
        'wall_time_s': wall_time_s,
        # more than the stable keys
        'error_unit': rec.error_unit,
        'initial_err_norm': float(error_norm[0]),
        'err_norm_at_T': float(error_norm[after][0]) if after.any() else None,
        'rms_err_after_T': float(math.sqrt(np.mean(error_norm[after] ** 2))) if after.any() else None,
        'min_pos_margin_rad': float(np.min(np.minimum(q - rec.q_min_rad, rec.q_max_rad - q))),
        'ticks': int(t.size),
        'unit_per_task': {name: TASK_UNITS[name] for name in settle},
        'tolerance_per_task': tolerance_per_task(rec, tolerance),
        'settle_time_s_per_task': settle,
        'max_err_after_T_per_task': max_after_per_task,
    }
    summary.update(torque_rate_per_term(s, period_s))
    summary.update(task_space_summary(max_after_per_task))
    summary.update(recovery_summary(rec, tolerance))
    summary.update(rec.extras)
    return summary


FINAL_WINDOW_S = 1.0


def torque_rate_per_term(series: Mapping[str, np.ndarray], period_s: float) -> dict:
    """max_torque_rate_per_term_nm_s: the largest |d/dt| (Nm/s, over ticks and joints, the first against zero)
    of each term of the SIT law's tau = barrier + d_hat + feedforward, barrier = tau - d_hat - feedforward;
    {} when the run did not record the terms (a baseline, or a run over ROS)."""
    if 'd_hat' not in series or not np.all(np.isfinite(series['d_hat'])) or not len(series['d_hat']):
        return {}
    terms = {'estimate': series['d_hat'], 'feedforward': series['feedforward'],
             'barrier': series['tau'] - series['d_hat'] - series['feedforward']}
    return {'max_torque_rate_per_term_nm_s': {name: peak_rate(term, period_s) for name, term in terms.items()}}


def peak_rate(torque_nm: np.ndarray, period_s: float) -> float:
    """max over ticks and joints of |x_k - x_{k-1}| / period (Nm/s), x_{-1} = 0: the first command follows zero."""
    return float(np.max(np.abs(np.diff(np.vstack([np.zeros(torque_nm.shape[1]), torque_nm]), axis=0))) / period_s)


def disturbance_end_s(plant: Mapping) -> float | None:
    """End (s) of the last wrench pulse of a scenario's plant section (None: no pulse)."""
    pulses = plant.get('wrench_pulses') or []
    return max((float(p['start_s']) + float(p['duration_s']) for p in pulses), default=None)


def recovery_summary(rec: Recording, tolerance: float | Mapping[str, float]) -> dict:
    """final_err: max |e| (stacked) over the last FINAL_WINDOW_S of the run; recovered_within_s: from
    the end of the last disturbance (rec.extras['disturbance_end_s']) until every task stays within its
    tolerance (None: never, or no disturbance); replans: the controller's recovery counter
    (rec.extras['replans'])."""
    t = rec.t_s
    error_norm = np.linalg.norm(rec.series['e'], axis=1)
    final = t >= t[-1] - FINAL_WINDOW_S if t.size else np.zeros(0, dtype=bool)
    end_s = rec.extras.get('disturbance_end_s')
    recovered = None
    if end_s is not None and t.size and t[-1] >= end_s:
        after = t >= end_s
        settled = settle_time_of(t[after], within_tolerance(rec, tolerance)[after])
        recovered = None if settled is None else max(settled - end_s, 0.0)
    return {'final_err': _max_or_zero(error_norm[final]), 'recovered_within_s': recovered,
            'replans': rec.extras.get('replans')}


def task_space_summary(max_err_after_T_per_task: Mapping[str, float]) -> dict:
    """Task-space runs: the largest position error (m) and posture error (1) after T, by norm."""
    keys = {'position': 'max_pos_err_after_T_m', 'posture': 'max_posture_err_after_T'}
    return {key: max_err_after_T_per_task[name] for name, key in keys.items() if name in max_err_after_T_per_task}
