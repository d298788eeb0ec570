"""Serialized JointStates judged by a StateInput, the usual one in one compiled call (pure: no rclpy
import).

A state whose byte layout (length, frame_id and names, the three counts) is that of the last message
whose shape the StateInput accepted is read by cdr.gather_known_state straight into the judgement's
scratch state, tested against the safe set on the way, and judged from there
(`StateInput.check_gathered`): one compiled call instead of a decode and a dozen Python steps. Any
other message goes through the full decoder and `StateInput.check`, and its layout becomes the known
one if its names and lengths pass. Both routes give the same verdict, state and detail
(test_raw_state).
"""
from __future__ import annotations

import numpy as np

from sit_controller.core import jit
from sit_controller.ros import cdr
from sit_controller.ros.state_input import StateInput
from sit_controller.ros.state_verdicts import StateVerdict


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
        return jit.compiled_entry(cdr.gather_known_state, b'', self.known_layout, self.decoder.names_buffer, *target)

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
        gather = self._gather if type(raw) is bytes else cdr.gather_known_state   # as rclpy takes them
        status, stamp_s = gather(raw, known, self.decoder.names_buffer, *self._target)
        if status != cdr.UNKNOWN_LAYOUT:
            self.gathered += 1
            return state_input.check_gathered(stamp_s, status == cdr.GATHERED_INSIDE)
        known[cdr.LENGTH] = -1
        verdict = state_input.check(*self.contents(raw))
        if state_input.shape_accepted:
            known[:] = self.decoder.layout
        return verdict
