"""Serialized JointStates judged by a StateInput, the usual one in one compiled call (pure: no rclpy
import).

A state whose byte layout (length, frame_id and names, the three counts) is that of the last message
whose shape the StateInput accepted is read by gather_known_state straight into the judgement's
scratch state, tested against the safe set on the way, and judged from there
(`StateInput.check_gathered`): one compiled call instead of a decode and a dozen Python steps. Any
other message goes through the full decoder and `StateInput.check`, and its layout becomes the known
one if its names and lengths pass. Both routes give the same verdict, state and detail
(test_raw_state).
"""
from __future__ import annotations

import numpy as np

from sit_controller.core import jit
from sit_controller.core.bounds import all_inside
from sit_controller.core.jit import kernel
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.decisions.state_verdicts import StateVerdict
from sit_controller.ros.loop import cdr
from sit_controller.ros.loop.cdr import COUNT_AT, COUNTS, DATA_AT, HEADER, LENGTH, NAMES_AT, NAMES_LENGTH

UNKNOWN_LAYOUT, GATHERED_INSIDE, GATHERED_OUTSIDE = 0, 1, 2     # gather_known_state's status


@kernel
def _u32_at(raw, offset):
    return raw[offset] | raw[offset + 1] << 8 | raw[offset + 2] << 16 | raw[offset + 3] << 24


@kernel
def gather_known_state(raw, layout, names_buffer, index, out, lo, hi):
    """If the serialized JointState raw has the layout of the message the decoder read last (its
    length, byte order, frame_id + name bytes and three counts; `JointStateDecoder.layout`,
    `names_buffer`): out = [position[index]; velocity[index]] and the test lo <= out <= hi
    (bounds.all_inside). Returns (status, stamp s = sec + nanosec 1e-9): GATHERED_INSIDE,
    GATHERED_OUTSIDE, or UNKNOWN_LAYOUT (nothing read: the full decoder's)."""
    names_length = layout[NAMES_LENGTH]
    if layout[LENGTH] != len(raw) or raw[1] != 1 or names_length < 0:   # the length, little-endian CDR
        return UNKNOWN_LAYOUT, 0.0
    for k in range(names_length):
        if raw[NAMES_AT + k] != names_buffer[k]:
            return UNKNOWN_LAYOUT, 0.0
    for j in range(3):
        if _u32_at(raw, layout[COUNT_AT + j]) != layout[COUNTS + j]:
            return UNKNOWN_LAYOUT, 0.0
    data = np.frombuffer(raw, np.uint8)
    stamp = data[HEADER:HEADER + 8]
    sec, nanosec = stamp[:4].view(np.int32)[0], stamp[4:].view(np.uint32)[0]
    position_at, velocity_at = layout[DATA_AT], layout[DATA_AT + 1]
    position = data[position_at:position_at + 8 * layout[COUNTS]].view(np.float64)
    velocity = data[velocity_at:velocity_at + 8 * layout[COUNTS + 1]].view(np.float64)
    for k in range(index.size):
        out[0, k] = position[index[k]]
        out[1, k] = velocity[index[k]]
    inside = all_inside(out, lo, hi)
    return (GATHERED_INSIDE if inside else GATHERED_OUTSIDE), sec + nanosec * 1e-9


class RawStateJudge:
    """`judge(raw, state_input)`: the verdict on serialized JointState bytes; raises cdr.CdrError if
    they are not one. `gathered` counts the messages judged by the compiled route."""

    def __init__(self):
        self.decoder = cdr.JointStateDecoder()
        self.known_layout = self.decoder.layout.copy()   # the decoder's once a shape passed (LENGTH -1: none)
        self.gathered = 0
        self._input: StateInput | None = None        # the StateInput of the last call, its gather_target()
        self._target: tuple = ()
        self._gather = self._compiled(np.zeros(0, np.intp), np.zeros((2, 0)), np.zeros((2, 0)), np.zeros((2, 0)))

    def _compiled(self, *target):
        """gather_known_state compiled for bytes, these buffers and StateInput.gather_target()'s types
        (loaded or compiled now, at construction: not on the first state)."""
        return jit.compiled_entry(gather_known_state, b'', self.known_layout, self.decoder.names_buffer, *target)

    def contents(self, raw: bytes) -> tuple:
        """Decode in full: (names, stamp_s, position, velocity), the arrays views into raw."""
        decoder = self.decoder
        decoder.decode(raw)
        return decoder.names, decoder.sec + decoder.nanosec * 1e-9, decoder.position, decoder.velocity

    def judge(self, raw: bytes, state_input: StateInput) -> StateVerdict:
        """state_input's verdict on raw (module docstring)."""
        if state_input is not self._input:           # its buffers, and the gathering compiled for their types
            self._input, self._target = state_input, state_input.gather_target()
            self._gather = self._compiled(*self._target)
        known = self.known_layout
        gather = self._gather if type(raw) is bytes else gather_known_state   # as rclpy takes them
        status, stamp_s = gather(raw, known, self.decoder.names_buffer, *self._target)
        if status != UNKNOWN_LAYOUT:
            self.gathered += 1
            return state_input.check_gathered(stamp_s, status == GATHERED_INSIDE)
        known[LENGTH] = -1
        verdict = state_input.check(*self.contents(raw))
        if state_input.shape_accepted:
            known[:] = self.decoder.layout
        return verdict
