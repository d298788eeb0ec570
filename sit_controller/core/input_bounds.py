"""The input the law can ask inside its barrier, against the torque limits (docs/theory.md, input feasibility), and
what it must be able to hold (docs/theory.md, disturbance authority): the disturbance estimate's range sized from
the rated payload, the check that keeps the loop the linear one the sampled-data bound covers until the barrier is
breached, and the check that the barrier holds the rated disturbance with the error inside the reference margin."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core.gain_bounds import rated_payload_inertias, sampled_gain_max
from sit_controller.core.param_spec import ConfigError
from sit_controller.models import rated_payload

INPUT_MARGIN_FRACTION = 0.05   # the largest input inside the barrier stays within (1 - this) tau_max_i
BRAKING_TORQUE_MIN_NM = 1e-6   # below, a joint has no torque left to brake (check_disturbance_authority refuses)


def rated_disturbance_nm() -> np.ndarray:
    """d_rated_i = max_q |g_payload,i(q)| + f_c,i (Nm): the rated payload's largest gravity torque over the tight
    limits (rated_payload.payload_gravity_max_nm) plus the model file's whole Coulomb friction, the unknown joint
    torque the estimate must be able to hold."""
    return rated_payload.payload_gravity_max_nm() + rated_payload.coulomb_friction_nm()


def disturbance_max_nm(p: Mapping[str, Any]) -> np.ndarray:
    """d_max (Nm, per joint): disturbance_estimate.max_nm, or rated_disturbance_nm when it is empty."""
    given = np.asarray(p['disturbance_estimate.max_nm'], dtype=float)
    return given if given.size else rated_disturbance_nm()


def braking_rad_s2(p: Mapping[str, Any]) -> np.ndarray:
    """a_j (rad/s^2, per joint): gains.braking_rad_s2, or when it is empty (tau_max_j - d_max_j - f_c,j) /
    max_q M_jj(q) under the rated payload (rated_payload_inertias): the deceleration joint j has left against the
    rated disturbance in its heaviest posture (docs/theory.md, braking surface)."""
    given = np.asarray(p['gains.braking_rad_s2'], dtype=float)
    if given.size:
        return given
    heaviest = np.max(np.diagonal(rated_payload_inertias(), axis1=1, axis2=2), axis=0)
    return np.maximum(braking_torque_nm(p), BRAKING_TORQUE_MIN_NM) / heaviest


def braking_torque_nm(p: Mapping[str, Any]) -> np.ndarray:
    """tau_max_j - d_max_j - f_c,j (Nm): the torque joint j has left against the rated disturbance."""
    return np.asarray(p['limits.tau_max_nm']) - disturbance_max_nm(p) - np.asarray(p['friction.coulomb_nm'])


def barrier_error_max_rad(p: Mapping[str, Any]) -> np.ndarray:
    """The largest |eps_j| (rad) with |zeta| < omega and eps_j(0) = 0 on the braking surface: omega / K_j where it
    ends inside the linear part, else omega^2 / (2 a_j) + e1_j / 2 (K phi(eps) = omega on the curve)."""
    omega, gains_k, braking = p['gains.omega'], np.asarray(p['gains.K']), braking_rad_s2(p)
    linear_end = braking / gains_k**2           # e1_j = a_j / K_j^2: the end of the linear part
    return np.where(omega / gains_k <= linear_end, omega / gains_k, omega**2 / (2.0 * braking) + 0.5 * linear_end)


def barrier_authority_nm(p: Mapping[str, Any]) -> np.ndarray:
    """H_i = c_max G_i omega (Nm): the largest joint torque the barrier term gives before a breach (joint space)."""
    return sampled_gain_max(p) * np.asarray(p['gains.joint_scale']) * p['gains.omega']


def _estimate_and_feedforward_nm(p: Mapping[str, Any]) -> np.ndarray:
    """d_max_i (with the estimate on) + f_c,i (Nm): what the estimate and the feed-forward can add to the torque."""
    estimate = disturbance_max_nm(p) if p['disturbance_estimate.rate'] > 0.0 else 0.0
    return estimate + np.asarray(p['friction.coulomb_nm'])


def largest_input_nm(p: Mapping[str, Any]) -> np.ndarray:
    """U_i = c_max G_i omega + d_max_i + f_c,i (Nm; d_max only with the estimate on): the largest |tau_i| the law
    can ask in joint space while |zeta| < omega (|zeta_i| <= |zeta|, c <= c_max, |d_hat_i| <= d_max_i, the
    feed-forward within f_c,i)."""
    return barrier_authority_nm(p) + _estimate_and_feedforward_nm(p)


def barrier_room_nm(p: Mapping[str, Any]) -> np.ndarray:
    """(1 - INPUT_MARGIN_FRACTION) tau_max_i - d_max_i (estimate on) - f_c,i (Nm): what the input check leaves the
    barrier term, c_max G_i omega <= this."""
    return (1.0 - INPUT_MARGIN_FRACTION) * np.asarray(p['limits.tau_max_nm']) - _estimate_and_feedforward_nm(p)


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
    barrier_room = barrier_room_nm(p)                               # what the estimate and feed-forward leave
    i = int(np.argmin(barrier_room / scale))                        # the joint that bounds omega the most
    where = (f'inside the barrier the law can ask c_max G_i omega + d_max_i + f_c,i = {asked[i]:.4g} Nm on joint '
             f'{i + 1} (c_max = {c_max:.4g} Nm s/rad, G_i = {scale[i]:g}), more than (1 - {INPUT_MARGIN_FRACTION:g}) '
             f'tau_max_i = {available[i]:.4g} Nm (docs/theory.md, input feasibility)')
    if barrier_room[i] <= 0.0:
        raise ConfigError(f'disturbance_estimate.max_nm[{i}]', float(disturbance_max_nm(p)[i]),
                          f'a value leaving the barrier term room: {where}')
    raise ConfigError('gains.omega', omega, f'omega <= {barrier_room[i] / (c_max * scale[i]):.4g} at this rho / omega, '
                      f'or a smaller gains.joint_scale[{i}]: {where}')


def breach_coefficient(p: Mapping[str, Any], c_max: float) -> float:
    """min(c_lo / f, c_max) (Nm s/rad): the law's coefficient on a breach, its denominator on the floor f omega
    (c_lo = 4 rho / omega, f = barrier.min_margin_fraction; c_max = gain_bounds.sampled_gain_max(p))."""
    return min(4.0 * p['gains.rho'] / p['gains.omega'] / p['barrier.min_margin_fraction'], c_max)


def breach_damping_nm_s(p: Mapping[str, Any]) -> np.ndarray:
    """D_i = min(c_lo / f, c_max) G_i (Nm s/rad): the joint damping of the law on a breach (breach_coefficient)."""
    return breach_coefficient(p, sampled_gain_max(p)) * np.asarray(p['gains.joint_scale'])


def check_breach_damping(p: Mapping[str, Any]) -> None:
    """D_i >= tau_max_i / dq_max_i (breach_damping_nm_s), joint and task space (W J = I: the law's joint damping is
    c G): on a breach an external joint torque within the robot's reach, |tau_ext,i| <= tau_max_i, drives the
    joint no faster than D_i v = tau_ext,i, inside its speed limit. Else ConfigError naming gains.joint_scale[i]
    and its lower bound."""
    damping = breach_damping_nm_s(p)
    needed = np.asarray(p['limits.tau_max_nm']) / np.asarray(p['limits.dq_max_rad_s'])
    for i in np.flatnonzero(damping < needed):
        scale = float(np.asarray(p['gains.joint_scale'])[i])
        raise ConfigError(f'gains.joint_scale[{i}]', scale,
                          f'G_i >= {scale * needed[i] / damping[i]:.4g} at these rho, omega, K: on a breach the law '
                          f'damps joint {i + 1} with min(c_lo / f, c_max) G_i = {damping[i]:.4g} Nm s/rad, less than '
                          f'tau_max_i / dq_max_i = {needed[i]:.4g}: a push the robot can resist would drive the joint '
                          f'past its speed limit (docs/theory.md, disturbance authority)')


def check_disturbance_authority(p: Mapping[str, Any]) -> None:
    """Joint space, whether the estimate is on or not: H_i >= d_max_i (the barrier alone holds the rated disturbance,
    the estimate's range, without a breach: its static zeta_i = d_max_i / (c G_i) stays below omega) and
    omega / K_i <= constraints.reference_margin_rad (while |zeta| < omega, eps_i' = -K_i eps_i + zeta_i from
    eps_i(0) = 0 keeps |eps_i| < omega / K_i, inside the margin every reference keeps from the limits). Else
    ConfigError naming gains.K[i], or gains.omega and its lower bound at this rho / omega. On the braking surface
    the error bound is barrier_error_max_rad. First, in both spaces, a rated disturbance that leaves every joint
    torque to brake (else ConfigError naming disturbance_estimate.max_nm[i]), and check_breach_damping."""
    left = braking_torque_nm(p)
    for i in np.flatnonzero(left < BRAKING_TORQUE_MIN_NM):
        raise ConfigError(f'disturbance_estimate.max_nm[{i}]', float(disturbance_max_nm(p)[i]),
                          f'a rated disturbance below tau_max_i - f_c,i = {left[i] + disturbance_max_nm(p)[i]:.4g} Nm: '
                          f'joint {i + 1} would have no torque left against it (empty: the rated payload and '
                          f'friction; docs/theory.md, braking surface)')
    check_breach_damping(p)
    if p['task.space'] != 'joint':
        return
    omega, gains_k = p['gains.omega'], np.asarray(p['gains.K'])
    margin = p['constraints.reference_margin_rad']
    error_max = barrier_error_max_rad(p)
    for i in np.flatnonzero(error_max > margin):
        raise ConfigError(f'gains.K[{i}]', float(gains_k[i]),
                          f'a larger K_i (or a smaller omega): inside the barrier |eps_i| stays below '
                          f'{error_max[i]:.4g} rad (omega / K_i on the linear part of the surface, '
                          f'omega^2 / (2 a_i) + a_i / (2 K_i^2) past it), more than the margin {margin:g} rad every '
                          f'reference keeps from the limits (constraints.reference_margin_rad; docs/theory.md, '
                          f'disturbance authority)')
    held, rated = barrier_authority_nm(p), disturbance_max_nm(p)
    short = held < rated
    if not np.any(short):
        return
    joint = int(np.argmax(np.where(short, rated / np.maximum(held, 1e-300), 0.0)))
    omega_min = float(np.max(rated / (held / omega)))
    raise ConfigError('gains.omega', omega,
                      f'omega >= {omega_min:.4g} at this rho / omega, or a larger gains.joint_scale[{joint}]: the '
                      f'barrier holds at most c_max G_i omega = {held[joint]:.4g} Nm on joint {joint + 1} before a '
                      f'breach, less than the rated disturbance d_max_i = {rated[joint]:.4g} Nm '
                      f'(disturbance_estimate.max_nm, empty: the rated payload and friction; docs/theory.md, '
                      f'disturbance authority)')
