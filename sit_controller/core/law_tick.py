"""The SIT law's per-tick kernels (core.law's equations, compiled): sit_tick, and joint_sit_tick for
the joint-space task tracking a joint quintic with the measurement low-pass, the task and the
reference inside; the records they read and write (params_dtype, state_dtype) and the telemetry
rows of its state. SitController (core.law) owns the buffers and calls them.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from sit_controller.core import constraints, saturation
from sit_controller.core.constraints import D_NORM, constraint_tick
from sit_controller.core.generators import tbg_offset
from sit_controller.core.jit import kernel
from sit_controller.core.references import quintic_fill
from sit_controller.core.saturation import limit_input
from sit_controller.core.tasks import joint_task_fill

FRICTION_SMOOTHING_RAD_S = 0.003   # v_f: the feed-forward's sign(dq_d), smoothed as tanh(dq_d / v_f)
FEEDFORWARD_TRANSITION_S = 0.02   # t_f: the friction feed-forward moves at most f_c / t_f (Nm/s) (docs/theory.md)

# rows of SitController's telemetry buffer (each (n,)), written by sit_tick
E, E_DOT, EPS, EPS_DOT, ZETA, TAU = range(6)


@functools.cache
def params_dtype(n: int) -> np.dtype:
    """Every parameter of a tick as one record, read by field name (the kernel cannot mix them up):
    the law's gains, the constraint law's and the limiter's parameters."""
    return np.dtype([('K', 'f8', (n,)), ('joint_scale', 'f8', (n,)), ('rho', 'f8'), ('omega', 'f8'),
                     ('min_margin', 'f8'), ('gain_max', 'f8'), ('estimate_gain', 'f8'), ('estimate_max', 'f8', (n,)),
                     ('coulomb_nm', 'f8', (n,)), ('feedforward_step_nm', 'f8', (n,)), ('braking', 'f8', (n,)),
                     *constraints.param_fields(n),
                     *saturation.param_fields(n)])


@functools.cache
def state_dtype(n: int) -> np.dtype:
    """Every buffer a tick writes as one record: the telemetry rows [E ... TAU], the constraint law's
    rows, the limiter's state, the disturbance estimate d_hat (Nm) and the friction feed-forward f (Nm)."""
    return np.dtype([('rows', 'f8', (TAU + 1, n)), ('d_hat', 'f8', (n,)), ('feedforward', 'f8', (n,)),
                     *constraints.state_fields(n),
                     *saturation.state_fields(n)])


@kernel
def low_pass(q, dq, gain, filtered):
    """In place, the first-order low-pass y += gain (x - y) of x = [q; dq] into filtered = [q_f; dq_f],
    gain = 1 - exp(-2 pi f_c dt)."""
    for i in range(q.size):
        filtered[0, i] += gain * (q[i] - filtered[0, i])
        filtered[1, i] += gain * (dq[i] - filtered[1, i])


@kernel
def joint_sit_tick(t_rel_s, dt_s, q, dq, filter_gain, reference_duration_s, filtered, x_stacked, reference_basis,
                   xr_stacked, W, horizon_s, e0_stacked, r_stacked, params, state):
    """sit_tick of the joint-space task (x = q: tasks.joint_task_fill, W = I) tracking a joint quintic
    (references.quintic_fill of its basis [x0; delta] and duration), on q, dq low-passed into filtered
    first when filter_gain < 1 (low_pass): all in one call."""
    if filter_gain < 1.0:
        low_pass(q, dq, filter_gain, filtered)
        return _joint_quintic_tick(t_rel_s, dt_s, filtered[0], filtered[1], x_stacked, reference_duration_s,
                                   reference_basis, xr_stacked, W, horizon_s, e0_stacked, r_stacked, params, state)
    return _joint_quintic_tick(t_rel_s, dt_s, q, dq, x_stacked, reference_duration_s, reference_basis, xr_stacked,
                               W, horizon_s, e0_stacked, r_stacked, params, state)


@kernel
def _joint_quintic_tick(t_rel_s, dt_s, q, dq, x_stacked, reference_duration_s, reference_basis, xr_stacked, W,
                        horizon_s, e0_stacked, r_stacked, params, state):
    joint_task_fill(q, dq, x_stacked)
    quintic_fill(t_rel_s, reference_duration_s, reference_basis, xr_stacked)
    return sit_tick(t_rel_s, dt_s, q, dq, x_stacked, xr_stacked, W, True, horizon_s, e0_stacked, r_stacked,
                    params, state)


def feedforward_rate_nm_s(coulomb_nm: np.ndarray) -> np.ndarray:
    """r_f = f_c / t_f (Nm/s, per joint), t_f = FEEDFORWARD_TRANSITION_S: the largest torque rate the friction
    feed-forward asks, whatever the reference does (a full sign flip, 2 f_c, takes 2 t_f)."""
    return np.asarray(coulomb_nm, dtype=float) / FEEDFORWARD_TRANSITION_S


@kernel
def _w_row_dot(i, W, vector, w_is_identity):
    """(W v)_i: row i of W = J^-1 times v (v_i when W is the identity, joint space)."""
    if w_is_identity:
        return vector[i]
    total = 0.0
    for j in range(vector.size):
        total += W[i, j] * vector[j]
    return total


@kernel
def braking_surface(eps, gain_k, braking):
    """K phi(eps): K eps up to |eps| = e1 = a / K^2, then sign(eps) sqrt(2 a (|eps| - e1 / 2)), the speed from
    which a deceleration a stops within |eps| - e1 / 2 (continuous with its slope K at e1)."""
    linear_end = braking / (gain_k * gain_k)
    if abs(eps) <= linear_end:
        return gain_k * eps
    return math.copysign(math.sqrt(2.0 * braking * (abs(eps) - 0.5 * linear_end)), eps)


@kernel
def row_braking(i, W, braking, w_is_identity):
    """a_i of task row i: min_j a_j / |W_ji|, the largest acceleration along row i every joint can give (a_i
    itself when W is the identity, joint space)."""
    if w_is_identity:
        return braking[i]
    least = math.inf
    for j in range(braking.size):
        if W[j, i] != 0.0:
            least = min(least, braking[j] / abs(W[j, i]))
    return least


@kernel
def friction_feedforward_step(feedforward_nm, coulomb_nm, dq_desired_rad_s, step_max_nm):
    """f+ = f + clip(f_c tanh(dq_d / v_f) - f, -r_f dt, r_f dt) (Nm): the Coulomb feed-forward at the
    reference's joint rate, moving toward its target by at most step_max_nm = r_f dt a tick
    (r_f = feedforward_rate_nm_s)."""
    change = coulomb_nm * math.tanh(dq_desired_rad_s / FRICTION_SMOOTHING_RAD_S) - feedforward_nm
    return feedforward_nm + min(max(change, -step_max_nm), step_max_nm)


@kernel
def sit_tick(t_rel_s, dt_s, q, dq, x_stacked, xr_stacked, W, w_is_identity, horizon_s, e0_stacked, r_stacked,
             params, state):
    """One tick of the law (module docstring), in place. params, state: records of params_dtype,
    state_dtype; state.rows [E ... TAU] = [e; e_dot; eps; eps_dot; zeta; tau]. Returns (|zeta|, gamma,
    |xi|, the coefficient c used, whether the denominator was floored (a breach), whether c was capped
    at c_max, any joint saturated, any joint rate-limited)."""
    tbg_offset(t_rel_s, horizon_s, e0_stacked, r_stacked)
    g = params[0]
    K, joint_scale, rows = g.K, g.joint_scale, state[0].rows
    n = q.size
    eps_sq = eps_dot_sq = zeta_sq = 0.0
    for i in range(n):
        e = x_stacked[0, i] - xr_stacked[0, i]
        e_dot = x_stacked[1, i] - xr_stacked[1, i]
        eps = e - r_stacked[0, i]
        eps_dot = e_dot - r_stacked[1, i]
        zeta = braking_surface(eps, K[i], row_braking(i, W, g.braking, w_is_identity)) + eps_dot
        rows[E, i], rows[E_DOT, i], rows[EPS, i], rows[EPS_DOT, i], rows[ZETA, i] = e, e_dot, eps, eps_dot, zeta
        eps_sq += eps * eps
        eps_dot_sq += eps_dot * eps_dot
        zeta_sq += zeta * zeta
    zeta_row = rows[ZETA]
    xi_norm, _ = constraint_tick(q, dq, zeta_row, dt_s, False, params, state[0].constraint_rows)
    zeta_norm = math.sqrt(zeta_sq)
    margin = g.omega - zeta_norm
    breach = margin < g.min_margin
    if breach:
        margin = g.min_margin
    eps_norm, eps_dot_norm = math.sqrt(eps_sq), math.sqrt(eps_dot_sq)
    gamma = 4.0 * max(1.0, eps_norm, eps_dot_norm, eps_norm * eps_dot_norm)
    coefficient = g.rho * (gamma + D_NORM * xi_norm) / margin
    capped = coefficient > g.gain_max
    if capped:
        coefficient = g.gain_max
    d_hat, saturated, rate_limited = state[0].d_hat, state[0].saturated, state[0].rate_limited   # the last tick's masks
    feedforward = state[0].feedforward
    for i in range(n):
        direction = joint_scale[i] * _w_row_dot(i, W, zeta_row, w_is_identity)
        if g.estimate_gain > 0.0 and not breach and not (saturated[i] or rate_limited[i]):
            d_hat[i] = min(max(d_hat[i] - dt_s * g.estimate_gain * direction, -g.estimate_max[i]), g.estimate_max[i])
        if g.coulomb_nm[i] > 0.0 or feedforward[i] != 0.0:
            feedforward[i] = friction_feedforward_step(feedforward[i], g.coulomb_nm[i],
                                                       _w_row_dot(i, W, xr_stacked[1], w_is_identity),
                                                       g.feedforward_step_nm[i])
        rows[TAU, i] = -coefficient * direction + d_hat[i] + feedforward[i]
    any_saturated, any_rate_limited = limit_input(rows[TAU], params, state)
    return zeta_norm, gamma, xi_norm, coefficient, breach, capped, any_saturated, any_rate_limited
