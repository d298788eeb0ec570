"""The input the law can ask inside its barrier, against the torque limits (docs/theory.md, input feasibility):
the disturbance estimate's range sized from the rated payload, and the check that keeps the loop the linear one
the sampled-data bound covers until the barrier is breached."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core.gain_bounds import sampled_gain_max
from sit_controller.core.param_spec import ConfigError
from sit_controller.models import rated_payload

INPUT_MARGIN_FRACTION = 0.05   # the largest input inside the barrier stays within (1 - this) tau_max_i


def rated_disturbance_nm() -> np.ndarray:
    """d_rated_i = max_q |g_payload,i(q)| + f_c,i (Nm): the rated payload's largest gravity torque over the tight
    limits (rated_payload.payload_gravity_max_nm) plus the model file's whole Coulomb friction, the unknown joint
    torque the estimate must be able to hold."""
    return rated_payload.payload_gravity_max_nm() + rated_payload.coulomb_friction_nm()


def disturbance_max_nm(p: Mapping[str, Any]) -> np.ndarray:
    """d_max (Nm, per joint): disturbance_estimate.max_nm, or rated_disturbance_nm when it is empty."""
    given = np.asarray(p['disturbance_estimate.max_nm'], dtype=float)
    return given if given.size else rated_disturbance_nm()


def largest_input_nm(p: Mapping[str, Any]) -> np.ndarray:
    """U_i = c_max G_i omega + d_max_i + f_c,i (Nm; d_max only with the estimate on): the largest |tau_i| the law
    can ask in joint space while |zeta| < omega (|zeta_i| <= |zeta|, c <= c_max, |d_hat_i| <= d_max_i, the
    feed-forward within f_c,i)."""
    estimate = disturbance_max_nm(p) if p['disturbance_estimate.rate'] > 0.0 else 0.0
    barrier = sampled_gain_max(p) * np.asarray(p['gains.joint_scale']) * p['gains.omega']
    return barrier + estimate + np.asarray(p['friction.coulomb_nm'])


def check_input_feasibility(p: Mapping[str, Any]) -> None:
    """Joint space: U_i <= (1 - INPUT_MARGIN_FRACTION) tau_max_i on every joint (largest_input_nm), so no joint
    saturates before a breach. Else ConfigError naming gains.omega and its bound at the same rho / omega (c_max
    depends on omega only through it), or disturbance_estimate.max_nm[i] when the estimate and the feed-forward
    alone leave no room. Task space (W = J^-1 between zeta and the joints) is not checked here."""
    if p['task.space'] != 'joint':
        return
    available = (1.0 - INPUT_MARGIN_FRACTION) * np.asarray(p['limits.tau_max_nm'])
    asked = largest_input_nm(p)
    if np.all(asked <= available):
        return
    c_max, scale, omega = sampled_gain_max(p), np.asarray(p['gains.joint_scale']), p['gains.omega']
    barrier_room = available - (asked - c_max * scale * omega)      # what the estimate and feed-forward leave
    i = int(np.argmin(barrier_room / scale))                        # the joint that bounds omega the most
    where = (f'inside the barrier the law can ask c_max G_i omega + d_max_i + f_c,i = {asked[i]:.4g} Nm on joint '
             f'{i + 1} (c_max = {c_max:.4g} Nm s/rad, G_i = {scale[i]:g}), more than (1 - {INPUT_MARGIN_FRACTION:g}) '
             f'tau_max_i = {available[i]:.4g} Nm (docs/theory.md, input feasibility)')
    if barrier_room[i] <= 0.0:
        raise ConfigError(f'disturbance_estimate.max_nm[{i}]', float(disturbance_max_nm(p)[i]),
                          f'a value leaving the barrier term room: {where}')
    raise ConfigError('gains.omega', omega, f'omega <= {barrier_room[i] / (c_max * scale[i]):.4g} at this rho / omega, '
                      f'or a smaller gains.joint_scale[{i}]: {where}')
