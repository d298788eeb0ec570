"""Whether a well-formed state is used, and what is held when it is: the rule StateInput applies after
a message's contents passed (pure: no rclpy import), compiled, so that the good path's one call
(ros.loop.good_path) and StateInput's judgement (the two-step path) run the same kernels.

    stamp <= last used stamp     NOT_NEWER (equal) or STAMP_BACKWARDS: nothing held
    outside the safe set         OUTSIDE_SAFE_SET: held (a real, fresh state), the fault latches
    a fault latched              FAULT_LATCHED: held
    stamp - last > max_gap_s     STAMP_JUMP: held (a stale gap: the node re-arms from it)
    otherwise                    ACCEPTED: held

The judgement's record (float64, RECORD_SIZE) carries what the rule reads and writes: the last used
stamp (s; -inf: none yet), the stale gap (s), whether the last used state was outside the safe set,
whether the message's names include unknown ones, and how many accepted states carried such names.
rows: StateInput.rows, [gathered; held; lo; hi], each (2, n) = [q; dq].
"""
from __future__ import annotations

import math

from sit_controller.core.jit import kernel

# the judgement's record
T_LAST_S, MAX_GAP_S, LAST_UNSAFE, UNKNOWN_NAMES, ACCEPTED_WITH_UNKNOWN_NAMES = range(5)
RECORD_SIZE = 5
# the rule's outcomes; from OUTSIDE_SAFE_SET on the state is used (held)
NOT_NEWER, STAMP_BACKWARDS, OUTSIDE_SAFE_SET, FAULT_LATCHED, STAMP_JUMP, ACCEPTED = range(6)
GATHERED, HELD, LOWER, UPPER = range(4)     # the rows of StateInput.rows


@kernel
def stamp_verdict(stamp_s, record, outside_safe_set, fault_latched):
    """The outcome (module docstring) for a state stamped stamp_s (s, finite) whose contents passed;
    nothing written."""
    t_last_s = record[T_LAST_S]
    if stamp_s <= t_last_s:
        return NOT_NEWER if stamp_s == t_last_s else STAMP_BACKWARDS
    if outside_safe_set:
        return OUTSIDE_SAFE_SET
    if fault_latched:
        return FAULT_LATCHED
    if t_last_s != -math.inf and stamp_s - t_last_s > record[MAX_GAP_S]:
        return STAMP_JUMP
    return ACCEPTED


@kernel
def hold_state(stamp_s, outcome, record, rows):
    """A used state (outcome >= OUTSIDE_SAFE_SET): held = gathered, the last used stamp = stamp_s, the
    unsafe flag set, an accepted one with unknown names counted."""
    gathered, held = rows[GATHERED], rows[HELD]
    for row in range(gathered.shape[0]):
        for i in range(gathered.shape[1]):
            held[row, i] = gathered[row, i]
    record[T_LAST_S] = stamp_s
    record[LAST_UNSAFE] = outcome == OUTSIDE_SAFE_SET
    if outcome == ACCEPTED and record[UNKNOWN_NAMES]:
        record[ACCEPTED_WITH_UNKNOWN_NAMES] += 1.0


@kernel
def take_state(stamp_s, record, outside_safe_set, fault_latched, rows):
    """stamp_verdict, then hold_state if the state is used: StateInput's judgement in time."""
    outcome = stamp_verdict(stamp_s, record, outside_safe_set, fault_latched)
    if outcome >= OUTSIDE_SAFE_SET:
        hold_state(stamp_s, outcome, record, rows)
    return outcome
