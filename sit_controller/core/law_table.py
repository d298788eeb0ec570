"""The law's buffers as one buffer table (core.buffer_table) and the tick on it: SitController's one
compiled entry, `law_tick_on_table`, which the node's good path (ros.loop.good_path) calls inside its
own compiled call on the same table.

LAW_BUFFERS is the one list of the arrays a tick reads and writes besides the params and state
records (law_tick): row k of a SitController's table is its LAW_BUFFERS[k] array. The `scalars` row
holds the tick's clock and switches, written by the tick (T_PREV_S) and by its owner (the others).
"""
from __future__ import annotations

import numpy as np

from sit_controller.core.buffer_table import matrix_at, vector_at
from sit_controller.core.jit import kernel
from sit_controller.core.law_tick import joint_sit_tick, sit_tick

# (name, dtype, ndim) of each row, in row order
LAW_BUFFERS = (('scalars', np.float64, 1), ('measured', np.float64, 2), ('filtered', np.float64, 2),
               ('x_stacked', np.float64, 2), ('reference_basis', np.float64, 2), ('xr_stacked', np.float64, 2),
               ('W', np.float64, 2), ('horizon_s', np.float64, 1), ('e0_stacked', np.float64, 2),
               ('r_stacked', np.float64, 2))
SCALARS, MEASURED, FILTERED, X_STACKED, REFERENCE_BASIS, XR_STACKED, W, HORIZON_S, E0_STACKED, R_STACKED = range(
    len(LAW_BUFFERS))
# the scalars row: arming time (s), last tick's state time (s), the low-pass gain (1: off), the joint quintic's
# duration (s), 1 if the tick is joint_sit_tick (a joint-space task tracking a joint quintic), 1 if W = I
T_ARMED_S, T_PREV_S, FILTER_GAIN, QUINTIC_DURATION_S, JOINT_QUINTIC, W_IS_IDENTITY = range(6)
SCALARS_SIZE = 6


@kernel
def law_tick_on_table(t_s, table, params, state):
    """One tick of the law at state time t_s (s) on the `measured` row [q; dq] (rad, rad/s):
    t_rel = t_s - t_armed, dt = max(t_s - t_prev, 0), then t_prev = t_s; joint_sit_tick (the low-pass,
    the task and the quintic inside) if JOINT_QUINTIC, else sit_tick on the state whose task and
    reference the caller evaluated (the `filtered` row when the low-pass is on, which the caller ran).
    Returns sit_tick's outputs (law_tick)."""
    scalars = vector_at(table, SCALARS, np.float64)
    t_rel_s, dt_s = t_s - scalars[T_ARMED_S], max(t_s - scalars[T_PREV_S], 0.0)
    scalars[T_PREV_S] = t_s
    measured, filtered = matrix_at(table, MEASURED, np.float64), matrix_at(table, FILTERED, np.float64)
    x_stacked, xr_stacked, w = (matrix_at(table, X_STACKED, np.float64), matrix_at(table, XR_STACKED, np.float64),
                                matrix_at(table, W, np.float64))
    horizon_s = vector_at(table, HORIZON_S, np.float64)
    e0_stacked, r_stacked = matrix_at(table, E0_STACKED, np.float64), matrix_at(table, R_STACKED, np.float64)
    if scalars[JOINT_QUINTIC] != 0.0:
        return joint_sit_tick(t_rel_s, dt_s, measured[0], measured[1], scalars[FILTER_GAIN],
                              scalars[QUINTIC_DURATION_S], filtered, x_stacked,
                              matrix_at(table, REFERENCE_BASIS, np.float64), xr_stacked, w, horizon_s, e0_stacked,
                              r_stacked, params, state)
    used = filtered if scalars[FILTER_GAIN] < 1.0 else measured
    return sit_tick(t_rel_s, dt_s, used[0], used[1], x_stacked, xr_stacked, w, scalars[W_IS_IDENTITY] != 0.0,
                    horizon_s, e0_stacked, r_stacked, params, state)
