"""The controller node's usual tick in one compiled call (pure: no rclpy import).

The 1 kHz path of a robot PC runs on cold caches: every Python call and every compiled call costs
microseconds there that it does not cost back to back (docs/realtime.md). The usual tick (the node
armed, a state with the known layout, inside the safe set, newer than the last and within the
stale gap, a joint-space task with a quintic) is therefore one compiled call, `good_path_tick`:

    raw_state.gather_known_state  ->  stamp_rule.stamp_verdict ACCEPTED  ->  stamp_rule.hold_state
    ->  law_table.law_tick_on_table on the held state  ->  u written into the serialized command

the kernels of the two-step path (raw_state.RawStateJudge and StateInput's stamp rule, then
SitController.tick), on the same buffers: the judgement's record and rows, the law's table, whose
`measured` row is the held state. Whatever the kernel writes is what the two steps would have
written, the last used stamp and the law's clock included. Anything else (a new layout, a state
outside the set, out of order or after a gap, a fault, task space) returns False before any write
but the judgement's scratch state, and the node takes the two-step path, which judges the same bytes
again. The node then tells the supervisor, whose STEP publishes the command and records the law's
outputs (SitController.record_outputs): commands and telemetry are the two-step path's bit for bit
(test_good_path, test_ros_fast_path).
"""
from __future__ import annotations

import numpy as np

from sit_controller.core.buffer_table import block_at, buffer_table, vector_at
from sit_controller.core.jit import compiled_entry, kernel
from sit_controller.core.law import SitController
from sit_controller.core.law_table import law_tick_on_table
from sit_controller.ros.decisions.stamp_rule import ACCEPTED, GATHERED, LOWER, UPPER, hold_state, stamp_verdict
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.loop.raw_state import GATHERED_INSIDE, RawStateJudge, gather_known_state

_NOT_USUAL = (False, 0.0, 0.0, 0.0, 0.0, False, False, False, False)

# the rows of good_path_tick's buffer table: (name, dtype, ndim); the law's own are its table's (law_table)
BUFFERS = (('layout', np.int64, 1), ('names_buffer', np.uint8, 1), ('index', np.int64, 1),
           ('judgement', np.float64, 3), ('record', np.float64, 1), ('command', np.float64, 1))
LAYOUT, NAMES_BUFFER, INDEX, JUDGEMENT, RECORD, COMMAND = range(len(BUFFERS))


@kernel
def good_path_tick(raw, table, law_buffers, params, state):
    """The usual tick (module docstring): (True, law_tick_on_table's eight outputs), u in command; or
    _NOT_USUAL with nothing written but the gathered rows. table: the judgement's and the command's
    arrays (rows BUFFERS: a compiled call converts each array it takes), law_buffers, params, state:
    SitController.table_arguments()."""
    judgement, record = block_at(table, JUDGEMENT, np.float64), vector_at(table, RECORD, np.float64)
    layout, names_buffer, index = (vector_at(table, LAYOUT, np.int64), vector_at(table, NAMES_BUFFER, np.uint8),
                                   vector_at(table, INDEX, np.int64))
    status, stamp_s = gather_known_state(raw, layout, names_buffer, index, judgement[GATHERED], judgement[LOWER],
                                         judgement[UPPER])
    if status != GATHERED_INSIDE or stamp_verdict(stamp_s, record, False, False) != ACCEPTED:
        return _NOT_USUAL
    hold_state(stamp_s, ACCEPTED, record, judgement)
    zeta_norm, gamma, xi_norm, coefficient, breach, capped, saturated, rate_limited = law_tick_on_table(
        stamp_s, law_buffers, params, state)
    command, u = vector_at(table, COMMAND, np.float64), state[0].u
    for i in range(command.size):
        command[i] = u[i]
    return True, zeta_norm, gamma, xi_norm, coefficient, breach, capped, saturated, rate_limited


class GoodPath:
    """`tick(raw)`: the usual tick of an armed node in one call, True if it was one (the command then
    written into `command`, the float64 view of the serialized command, and the law's outputs in
    `outputs`), False if the node's two-step path must take the state (nothing done)."""

    def __init__(self, raw_judge: RawStateJudge, state_input: StateInput, controller: SitController,
                 command: np.ndarray):
        law_arguments = controller.table_arguments()
        if law_arguments is None:
            raise ValueError('the good path runs the joint-space tick (SitController.table_arguments)')
        if controller.measured.ctypes.data != state_input.held.ctypes.data:
            raise ValueError("the law must tick on the judgement's held state (SitController(measured=held))")
        self._state_input = state_input
        self._buffers = buffer_table(BUFFERS, (raw_judge.known_layout, raw_judge.decoder.names_buffer,
                                               state_input.gather_target()[0], state_input.rows, state_input.record,
                                               command))
        self._arguments = (self._buffers.table, *law_arguments)      # self._buffers keeps the arrays alive
        self._entry = compiled_entry(good_path_tick, b'', *self._arguments)
        self.outputs: tuple = _NOT_USUAL[1:]
        self.ticks = 0

    def tick(self, raw: bytes) -> bool:
        """The usual tick on the serialized state raw, its command written; False (nothing done) if raw
        is not one."""
        if type(raw) is not bytes or self._state_input.fault is not None:
            return False
        result = self._entry(raw, *self._arguments)
        if not result[0]:
            return False
        self.outputs = result[1:]
        self.ticks += 1
        return True
