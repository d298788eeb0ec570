"""The state judgement's verdicts (pure: no rclpy import): what the node does with a judged state.

    action   what the node does                                              reasons
    STEP     use the state: q, dq, t_s updated                               None (accepted)
    IGNORE   drop the message; the last command is held (the forwarder holds missing_joints,
             it); if no valid state follows within state_timeout_s the node's duplicate_joints,
             stale check commands zero. q, dq, t_s untouched                  position_length,
                                                                             velocity_missing,
                                                                             velocity_length,
                                                                             non_finite,
                                                                             stamp_invalid,
                                                                             not_newer,
                                                                             stamp_backwards
    RESTART  like a stale gap: zero torque, disarm, re-arm from this state    stamp_jump
             (fresh generators, t = 0 at its stamp); q, dq, t_s updated
    FAULT    the robot is outside the safe set: zero torque and an error     position_outside_limits,
             state, latched until StateInput.clear_fault() (~/rearm)         velocity_absurd
             succeeds; q, dq, t_s updated (they are real, reported)
    ZERO     a well-formed, safe state while a fault is latched: answer      fault_latched
             zero; q, dq, t_s updated (~/rearm re-arms from it)
"""
from __future__ import annotations

import dataclasses
import enum


class Action(enum.StrEnum):
    """What the node does with a judged state (the table above)."""

    STEP = 'step'
    IGNORE = 'ignore'
    RESTART = 'restart'
    FAULT = 'fault'
    ZERO = 'zero'


@dataclasses.dataclass(frozen=True)
class StateVerdict:
    """What to do with one state message; `reason` None means accepted."""

    reason: str | None
    action: Action
    counter: str        # the /diagnostics key that counts it

    @property
    def accepted(self) -> bool:
        """Whether the state is taken (no reason to refuse it)."""
        return self.reason is None


def _verdict(reason: str, action: Action) -> StateVerdict:
    counter = reason if reason == 'not_newer' else f'invalid_{reason}'
    return StateVerdict(reason, action, counter)


ACCEPTED = StateVerdict(None, Action.STEP, 'accepted')
VERDICTS: dict[str, StateVerdict] = {reason: _verdict(reason, action) for reason, action in (
    ('stamp_invalid', Action.IGNORE),
    ('duplicate_joints', Action.IGNORE),
    ('missing_joints', Action.IGNORE),
    ('position_length', Action.IGNORE),
    ('velocity_missing', Action.IGNORE),
    ('velocity_length', Action.IGNORE),
    ('non_finite', Action.IGNORE),
    ('not_newer', Action.IGNORE),
    ('stamp_backwards', Action.IGNORE),
    ('stamp_jump', Action.RESTART),
    ('position_outside_limits', Action.FAULT),
    ('velocity_absurd', Action.FAULT),
)}
VERDICTS['fault_latched'] = StateVerdict('fault_latched', Action.ZERO, 'states_while_faulted')
COUNTERS: tuple[str, ...] = tuple(v.counter for v in VERDICTS.values())
_REPORTS = {   # action -> (what happened, what the node does about it), for the log
    Action.IGNORE: ('state ignored', 'the last command is held'),
    Action.RESTART: ('state gap', 'zero torque, re-armed from this state'),
    Action.FAULT: ('SAFETY FAULT', 'zero torque until re-armed (~/rearm)'),
    Action.ZERO: ('fault latched', 'answered with zero torque'),
    Action.STEP: ('state', 'used'),
}


class Reporter:
    """At most one log line per reason per `period_s`, with the count of those left out."""

    def __init__(self, period_s: float = 1.0):
        self.period_s = float(period_s)
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def line(self, verdict: StateVerdict, detail: str, now_s: float) -> str | None:
        """The log line for this verdict now, or None when throttled."""
        reason = verdict.reason or 'accepted'
        last = self._last.get(reason)
        if last is not None and now_s - last < self.period_s:
            self._suppressed[reason] = self._suppressed.get(reason, 0) + 1
            return None
        self._last[reason] = now_s
        more = self._suppressed.pop(reason, 0)
        what, reaction = _REPORTS[verdict.action]
        suffix = f' (+{more} more in the last {self.period_s:g} s)' if more else ''
        return f'{what} ({reason}): {detail}; {reaction}{suffix}'
