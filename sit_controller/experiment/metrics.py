"""Summary figures of a run (the keys of summary.json), computed from a Recording."""
from __future__ import annotations

import math

import numpy as np

from sit_controller.experiment.recording import Recording


def settle_time_s(t_s: np.ndarray, error_norm: np.ndarray, tolerance: float) -> float | None:
    """First time after which |e| stays below tolerance for the rest of the run (None: never)."""
    above = np.flatnonzero(error_norm >= tolerance)
    if above.size == 0:
        return float(t_s[0])
    if above[-1] + 1 >= t_s.size:
        return None
    return float(t_s[above[-1] + 1])


def _max_or_zero(values: np.ndarray) -> float:
    return float(np.max(values)) if values.size else 0.0


def summarize(rec: Recording, *, scenario: str, controller: str, tolerance: float,
              wall_time_s: float, period_s: float = 0.001) -> dict:
    """The summary keys of the foundation issue (stable), plus a few more."""
    t, s = rec.t_s, rec.series
    error_norm = np.linalg.norm(s['e'], axis=1)
    after = t >= rec.horizon_s
    q, dq, u = s['q'], s['dq'], s['u']
    pos_violation = np.maximum(np.maximum(rec.q_min_rad - q, q - rec.q_max_rad), 0.0)
    vel_violation = np.maximum(np.abs(dq) - rec.dq_max_rad_s, 0.0)
    u_steps = np.diff(np.vstack([np.zeros(u.shape[1]), u]), axis=0)   # the first command follows zero
    zeta = s['zeta_norm']
    summary = {
        'scenario': scenario,
        'controller': controller,
        'T_s': rec.horizon_s,
        'tolerance': tolerance,
        'settle_time_s': settle_time_s(t, error_norm, tolerance),
        'max_err_after_T': _max_or_zero(error_norm[after]),
        'eps_bound': rec.eps_bound,
        'max_pos_violation_rad': float(pos_violation.max()),
        'max_vel_violation_rad_s': float(vel_violation.max()),
        'max_torque_ratio': float(np.max(np.abs(u) / rec.tau_max_nm)),
        'max_torque_rate_nm_s': float(np.max(np.abs(u_steps)) / period_s),
        'saturation_fraction_after_T': float(s['saturated'][after].mean()) if after.any() else 0.0,
        'rate_limited_fraction_after_T': float(s['rate_limited'][after].mean()) if after.any() else 0.0,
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
    }
    summary.update(task_space_summary(rec))
    summary.update(recovery_summary(rec, tolerance))
    summary.update(rec.extras)
    return summary


FINAL_WINDOW_S = 1.0


def disturbance_end_s(plant: dict) -> float | None:
    """End (s) of the last wrench pulse of a scenario's plant section (None: no pulse)."""
    pulses = plant.get('wrench_pulses') or []
    return max((float(p['start_s']) + float(p['duration_s']) for p in pulses), default=None)


def recovery_summary(rec: Recording, tolerance: float) -> dict:
    """final_err: max |e| over the last FINAL_WINDOW_S of the run; recovered_within_s: from the end of
    the last disturbance (rec.extras['disturbance_end_s']) until |e| stays below tolerance (None:
    never, or no disturbance); replans: the controller's recovery counter (rec.extras['replans'])."""
    t = rec.t_s
    error_norm = np.linalg.norm(rec.series['e'], axis=1)
    final = t >= t[-1] - FINAL_WINDOW_S if t.size else t.astype(bool)
    end_s = rec.extras.get('disturbance_end_s')
    recovered = None
    if end_s is not None and t.size and t[-1] >= end_s:
        after = t >= end_s
        settled = settle_time_s(t[after], error_norm[after], tolerance)
        recovered = None if settled is None else max(settled - end_s, 0.0)
    return {'final_err': _max_or_zero(error_norm[final]), 'recovered_within_s': recovered,
            'replans': rec.extras.get('replans')}


def task_space_summary(rec: Recording) -> dict:
    """Task-space runs: the largest position error (m) and posture error (1) after T, by norm."""
    after = rec.t_s >= rec.horizon_s
    out = {}
    for name, key in (('position', 'max_pos_err_after_T_m'), ('posture', 'max_posture_err_after_T')):
        e = rec.task_columns(name)
        if e is not None:
            out[key] = _max_or_zero(np.linalg.norm(e[after], axis=1))
    return out
