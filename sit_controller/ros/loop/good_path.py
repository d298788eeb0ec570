"""The controller node's usual tick in one compiled call (pure: no rclpy import).

The 1 kHz path of a robot PC runs on cold caches: every Python call and every compiled call costs
microseconds there that it does not cost back to back (docs/realtime.md). The usual tick (the node
armed, a state with the known layout, inside the safe set, newer than the last and within the
stale gap, a joint-space task with a quintic) is therefore one compiled call, `good_path_tick`:

    raw_state.gather_known_state -> the stamp's order and gap (StateInput's ACCEPTED case)
    -> the state held       -> law_tick.joint_sit_tick on it  -> u written into the serialized command

with the same kernels as the two-step path (raw_state.RawStateJudge, then SitController.step), and
none of its state touched unless the whole tick is the usual one. Anything else (a new layout, a
state outside the set or out of order, a fault, not armed, task space) returns False before any
write but the judgement's scratch state, and the node takes the two-step path, which judges the
same bytes again. Afterwards `GoodPath.tick` records what the kernel did as the two steps would
have (`GoodPath.record`: StateInput.accept_gathered, SitController.record_tick), after the
command's publish: commands and telemetry are the same bit for bit (test_good_path, test_ros_fast_path).
"""
from __future__ import annotations

import math

import numpy as np

from sit_controller.core.buffer_table import block_at, buffer_table, matrix_at, vector_at
from sit_controller.core.jit import compiled_entry, kernel
from sit_controller.core.law import SitController, joint_sit_tick
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.loop.raw_state import GATHERED_INSIDE, RawStateJudge, gather_known_state

_NOT_USUAL = (False, 0.0, 0.0, 0.0, 0.0, 0.0, False, False, False, False)


# the rows of good_path_tick's buffer table: (name, dtype, ndim), in the order the kernel views them
BUFFERS = (('layout', np.int64, 1), ('names_buffer', np.uint8, 1), ('index', np.int64, 1),
           ('judgement', np.float64, 3), ('filtered', np.float64, 2), ('x_stacked', np.float64, 2),
           ('reference_basis', np.float64, 2), ('xr_stacked', np.float64, 2), ('W', np.float64, 2),
           ('horizon_s', np.float64, 1), ('e0_stacked', np.float64, 2), ('r_stacked', np.float64, 2),
           ('command', np.float64, 1))


@kernel
def good_path_tick(raw, t_last_s, max_gap_s, t_armed_s, t_prev_s, filter_gain, reference_duration_s, table,
                   params, state):
    """The usual tick (module docstring): (True, stamp s, joint_sit_tick's eight outputs), u in command;
    or _NOT_USUAL with nothing written but the gathered rows. table: the arrays fixed for a node's life
    as one buffer table (core.buffer_table, rows BUFFERS: a compiled call converts each array it takes),
    params and state the law's records."""
    layout, names_buffer, index = vector_at(table, 0, np.int64), vector_at(table, 1, np.uint8), vector_at(
        table, 2, np.int64)
    judgement = block_at(table, 3, np.float64)
    filtered, x_stacked, reference_basis, xr_stacked, W = (
        matrix_at(table, 4, np.float64), matrix_at(table, 5, np.float64), matrix_at(table, 6, np.float64),
        matrix_at(table, 7, np.float64), matrix_at(table, 8, np.float64))
    horizon_s, e0_stacked, r_stacked = (vector_at(table, 9, np.float64), matrix_at(table, 10, np.float64),
                                        matrix_at(table, 11, np.float64))
    command = vector_at(table, 12, np.float64)
    gathered, held, lo, hi = judgement[0], judgement[1], judgement[2], judgement[3]
    status, stamp_s = gather_known_state(raw, layout, names_buffer, index, gathered, lo, hi)
    if status != GATHERED_INSIDE or not stamp_s > t_last_s:
        return _NOT_USUAL
    if t_last_s != -math.inf and stamp_s - t_last_s > max_gap_s:      # a stale gap: the node re-arms
        return _NOT_USUAL
    for row in range(2):
        for i in range(held.shape[1]):
            held[row, i] = gathered[row, i]
    zeta_norm, gamma, xi_norm, coefficient, breach, capped, saturated, rate_limited = joint_sit_tick(
        stamp_s - t_armed_s, max(stamp_s - t_prev_s, 0.0), held[0], held[1], filter_gain, reference_duration_s,
        filtered, x_stacked, reference_basis, xr_stacked, W, horizon_s, e0_stacked, r_stacked, params, state)
    u = state[0].u
    for i in range(command.size):
        command[i] = u[i]
    return True, stamp_s, zeta_norm, gamma, xi_norm, coefficient, breach, capped, saturated, rate_limited


class GoodPath:
    """`tick(raw)`: the usual tick of an armed node in one call, True if it was one (the command then
    written into `command`, the float64 view of the serialized command: publish it, then `record()`),
    False if the node's two-step path must take the state (nothing to record)."""

    def __init__(self, raw_judge: RawStateJudge, state_input: StateInput, controller: SitController,
                 command: np.ndarray):
        inputs = controller.joint_tick_inputs()
        if inputs is None:
            raise ValueError('the good path runs the joint-space tick (SitController.joint_tick_inputs)')
        self._duration_s, buffers = inputs
        self._raw_judge, self._state_input, self._controller = raw_judge, state_input, controller
        *law_arrays, params, state = buffers
        arrays = (raw_judge.known_layout, raw_judge.decoder.names_buffer, state_input.gather_target()[0],
                  state_input.rows, *law_arrays, command)
        self._buffers = buffer_table(*((name, array, dtype, ndim)
                                       for (name, dtype, ndim), array in zip(BUFFERS, arrays, strict=True)))
        self._fixed = (self._buffers.table, params, state)    # self._buffers keeps the arrays alive
        self._entry = compiled_entry(good_path_tick, b'', 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *self._fixed)
        self._result: tuple = _NOT_USUAL
        self.ticks = 0

    def tick(self, raw: bytes) -> bool:
        """The usual tick on the serialized state raw, its command written; False (nothing done) if raw
        is not one."""
        state_input, controller = self._state_input, self._controller
        if type(raw) is not bytes or state_input.fault is not None:
            return False
        self._result = result = self._entry(
            raw, state_input.t_s, state_input.max_gap_s, controller.t_armed_s, controller.t_prev_s,
            controller.filter_gain, self._duration_s, *self._fixed)
        return result[0]

    def record(self) -> None:
        """After a tick that returned True (and its command's publish): the judgement and the law told
        what the kernel did, as the two-step path records it."""
        _, stamp_s, *out = self._result
        self._raw_judge.gathered += 1
        self._state_input.accept_gathered(stamp_s)
        self._controller.record_tick(stamp_s, out)
        self.ticks += 1
