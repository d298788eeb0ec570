"""The one place where a joint-state message is judged (pure: no rclpy import).

`StateInput.check(names, stamp_s, position, velocity)` takes a JointState's contents (names: a
sequence of str; stamp in seconds; position / velocity: sequences or numpy arrays, as rclpy or a
raw CDR decoder gives them), matches the configured joints by name (any order; extra names are
ignored and counted), and returns a `state_verdicts.StateVerdict` saying what the controller must
do (its `Action`: STEP, IGNORE, RESTART, FAULT, ZERO; the table in ros/decisions/state_verdicts.py).

Checks, in this order (the first failing one names the verdict): stamp finite; names distinct
(`duplicate_joints`) and containing every configured joint (`missing_joints`); position length =
names length; velocity present and of that length; the configured joints' values finite; stamp
newer than the last used one (equal: `not_newer`, older: `stamp_backwards`); positions inside
[q_min - tol, q_max + tol] and |dq| <= velocity_factor * dq_max (when limits are given); a forward
stamp gap > max_gap_s since the last used state (`stamp_jump`). From the stamp's order on, the rule and
the state it holds are ros.decisions.stamp_rule's kernels, which the good path's one call runs too.

On the good path nothing is allocated: the name -> index map is cached (recomputed only when the
names change) and the verdict is a shared constant. `detail` holds a human-readable description
of the last non-accepted verdict (for the log); `state_verdicts.Reporter` throttles those lines.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sit_controller.core.bounds import all_inside, gather_inside
from sit_controller.core.jit import compiled_entry
from sit_controller.ros.decisions import stamp_rule
from sit_controller.ros.decisions.stamp_rule import ACCEPTED_WITH_UNKNOWN_NAMES, LAST_UNSAFE, MAX_GAP_S, T_LAST_S
from sit_controller.ros.decisions.state_verdicts import ACCEPTED, VERDICTS, StateVerdict

VELOCITY_FACTOR = 2.0          # |dq| above this multiple of dq_max is not a speed the robot can have
POSITION_TOLERANCE_RAD = 0.0   # the configured limits are already the tighter table (models.Q_MIN_TIGHT_RAD)
_MAX_DETAIL = 240
_NO_LIMIT = 1e200


def _short(value) -> str:
    text = repr(list(value)) if not isinstance(value, str) else value
    return text if len(text) <= _MAX_DETAIL else text[:_MAX_DETAIL] + '...'


class StateInput:
    """Judges JointState contents and extracts q, dq (configured joint order) into fixed arrays.

    joint_names: the names as they appear in the message (arm prefix included).
    q_min, q_max, dq_max: the controller's limits; None disables the safe-set checks (FAULT).
    max_gap_s: a forward stamp gap above it is `stamp_jump` (set it to the state timeout).
    """

    def __init__(self, joint_names: Sequence[str], q_min=None, q_max=None, dq_max=None, *,
                 max_gap_s: float = math.inf, velocity_factor: float = VELOCITY_FACTOR,
                 position_tolerance_rad: float = POSITION_TOLERANCE_RAD):
        self.joint_names = tuple(joint_names)
        n = len(self.joint_names)
        # the judgement's buffers, one array (a compiled call converts one argument, not four): the
        # message's q, dq before judgement; the used q, dq; the safe set's lower and upper bounds
        self._rows = np.zeros((4, 2, n))
        self._new, self._state, self._lo, self._hi = self._rows
        self.q, self.dq = self._state         # views, updated in place
        # what the stamp rule reads and writes (stamp_rule's record: the last used stamp, the gap, ...)
        self.record = np.zeros(stamp_rule.RECORD_SIZE)
        self.record[T_LAST_S], self.record[MAX_GAP_S] = -math.inf, max_gap_s
        self.velocity_factor = float(velocity_factor)
        self.fault: str | None = None         # latched FAULT reason
        self.fault_detail = ''
        self.detail = ''                      # description of the last non-accepted verdict
        self.unknown_names: tuple[str, ...] = ()   # names in the message that are not configured
        # the safe set as stacked bounds lo <= [q; dq] <= hi. Without limits: finiteness only, with
        # bounds +-1e200 (finite: inf - inf and overflow warnings cannot happen on any float input)
        self._limits = q_min is not None
        self._lo[:], self._hi[:] = -_NO_LIMIT, _NO_LIMIT
        if self._limits:
            self._lo[0] = np.asarray(q_min, dtype=float) - position_tolerance_rad
            self._hi[0] = np.asarray(q_max, dtype=float) + position_tolerance_rad
            self._hi[1] = self.velocity_factor * np.asarray(dq_max, dtype=float)
            self._lo[1] = -self._hi[1]
        self.shape_accepted = False           # the last message's names and lengths passed (judge_contents)
        self._names_list: list[str] | None = None
        self._index: list[int] = []
        self._index_arr = np.zeros(n, dtype=np.intp)
        self._identity = False
        self._name_problem: tuple[str, str] | None = None
        self._q_new, self._dq_new = self._new
        self._inside = all_inside(self._new, self._lo, self._hi)   # loads the compiled tests now
        self._take = compiled_entry(stamp_rule.take_state, 0.0, self.record, False, False, self._rows)
        for writeable in (True, False):       # decoded views into message bytes are read-only
            values = np.zeros(n)
            values.flags.writeable = writeable
            gather_inside(values, values, self._index_arr, self._new, self._lo, self._hi)

    # ------------------------------------------------------------------ names
    def _map_names(self, names) -> None:
        names_list = [str(name) for name in names]
        self._names_list = names_list
        self._name_problem = None
        lookup: dict[str, int] = {}
        duplicates = []
        for i, name in enumerate(names_list):
            if name in lookup:
                duplicates.append(name)
            lookup[name] = i
        if duplicates:
            self._name_problem = ('duplicate_joints', f'joint names repeated in the message: {_short(duplicates)}')
            return
        missing = [name for name in self.joint_names if name not in lookup]
        if missing:
            self._name_problem = ('missing_joints', (f'configured joints {_short(missing)} not in the message '
                                                     f'(names {_short(names_list)})'))
            return
        self._index = [lookup[name] for name in self.joint_names]
        self._index_arr[:] = self._index
        self._identity = self._index == list(range(len(self.joint_names)))
        known = set(self.joint_names)
        self.unknown_names = tuple(name for name in names_list if name not in known)
        self.record[stamp_rule.UNKNOWN_NAMES] = bool(self.unknown_names)

    @property
    def t_s(self) -> float:
        """Stamp (s) of the last used state (-inf: none since the start or forget_time)."""
        return float(self.record[T_LAST_S])

    @property
    def max_gap_s(self) -> float:
        """A forward stamp gap above it (s) is `stamp_jump`."""
        return float(self.record[MAX_GAP_S])

    @property
    def messages_with_unknown_names(self) -> int:
        """Accepted messages that carried names not configured."""
        return int(self.record[ACCEPTED_WITH_UNKNOWN_NAMES])

    def _names_changed(self, names) -> bool:
        if self._names_list is None:
            return True
        try:
            return not bool(names == self._names_list)    # a copy is kept: in-place edits are seen
        except (TypeError, ValueError):                   # e.g. an array of names: compare as a list
            return True

    # ------------------------------------------------------------------ judgement
    def _reject(self, reason: str, detail: str) -> StateVerdict:
        self.detail = detail
        return VERDICTS[reason]

    def _extract(self, values, out: np.ndarray) -> None:
        if self._identity and len(values) == out.size:
            out[:] = values
        elif isinstance(values, np.ndarray):
            np.take(values, self._index_arr, out=out)
        else:
            out[:] = [values[i] for i in self._index]

    def judge_contents(self, names, position, velocity) -> StateVerdict | None:
        """Content checks (names, lengths, finiteness) into the scratch state; None if well-formed.

        Sets `_inside`: the values are finite and inside the safe set (the one fast test), and
        `shape_accepted`: the names and lengths passed (a gathering of the same layout may skip them).
        """
        self.shape_accepted = False
        if self._names_changed(names):
            self._map_names(names)
        if self._name_problem is not None:
            return self._reject(*self._name_problem)
        n_names = len(names)               # the names just mapped, or equal to them
        if len(position) != n_names:
            return self._reject('position_length', f'{len(position)} positions for {n_names} names')
        if len(velocity) == 0:
            return self._reject('velocity_missing', f'no velocities ({n_names} names)')
        if len(velocity) != n_names:
            return self._reject('velocity_length', f'{len(velocity)} velocities for {n_names} names')
        self.shape_accepted = True
        if _is_float64_vector(position) and _is_float64_vector(velocity):    # a decoded message: one call
            self._inside = gather_inside(position, velocity, self._index_arr, self._new, self._lo, self._hi)
        else:
            try:
                self._extract(position, self._q_new)
                self._extract(velocity, self._dq_new)
            except (TypeError, ValueError, OverflowError) as err:    # not numbers at all
                return self._reject('non_finite', f'values are not numbers ({type(err).__name__}: {err})')
            self._inside = all_inside(self._new, self._lo, self._hi)      # the one fast test (compiled)
        return None if self._inside else self._non_finite()

    def _non_finite(self) -> StateVerdict | None:
        """The non_finite verdict if a gathered value is not finite, else None."""
        q_new, dq_new = self._q_new, self._dq_new
        bad = [f'{self.joint_names[i]} q={float(q_new[i])!r} dq={float(dq_new[i])!r}'
               for i in range(q_new.size) if not (math.isfinite(q_new[i]) and math.isfinite(dq_new[i]))]
        if bad:
            return self._reject('non_finite', 'non-finite values: ' + ', '.join(bad))
        return None

    def _unsafe(self) -> StateVerdict | None:
        """After judge_contents: the FAULT verdict if the (finite) state is outside the safe set."""
        if self._inside or not self._limits:
            return None
        q, dq = self._q_new, self._dq_new
        for i in range(q.size):
            if not self._lo[0, i] <= q[i] <= self._hi[0, i]:
                return self._reject('position_outside_limits',
                                    f'{self.joint_names[i]} at {q[i]:.6g} rad, outside the limits '
                                    f'[{self._lo[0, i]:.6g}, {self._hi[0, i]:.6g}] rad')
        for i in range(dq.size):
            if not abs(dq[i]) <= self._hi[1, i]:
                return self._reject('velocity_absurd',
                                    f'{self.joint_names[i]} at {dq[i]:.6g} rad/s, |dq| above '
                                    f'{self._hi[1, i]:.6g} rad/s ({self.velocity_factor:g} x dq_max)')
        return None

    def check(self, names, stamp_s: float, position, velocity) -> StateVerdict:
        """Judge one message; see the module docstring for the verdicts. Never raises."""
        try:
            stamp_s = float(stamp_s)
        except (TypeError, ValueError):
            stamp_s = math.nan
        if not math.isfinite(stamp_s):
            return self._reject('stamp_invalid', f'header stamp {stamp_s!r} is not a finite time')
        problem = self.judge_contents(names, position, velocity)
        if problem is not None:
            return problem
        return self._judge_in_time(stamp_s)

    def check_gathered(self, stamp_s: float, inside: bool) -> StateVerdict:
        """check() of a message whose configured joints the caller has gathered into `gather_target()`
        with the mapping of the last message whose shape was accepted (`shape_accepted`), and tested
        against its bounds (`inside`): raw_state.gather_known_state. stamp_s: finite (a CDR stamp)."""
        self._inside = inside
        problem = None if inside else self._non_finite()
        return problem if problem is not None else self._judge_in_time(stamp_s)

    def gather_target(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(index, out, lo, hi) for a compiled gathering: out = [position[index]; velocity[index]] in the
        configured joint order, then lo <= out <= hi (the safe set; finiteness only without limits)."""
        return self._index_arr, self._new, self._lo, self._hi

    @property
    def held(self) -> np.ndarray:
        """The used state [q; dq] (2, n), updated in place (q and dq are its rows)."""
        return self._state

    @property
    def rows(self) -> np.ndarray:
        """(4, 2, n): [gather_target()'s out; held; lo; hi], one array (the good path's)."""
        return self._rows

    def _judge_in_time(self, stamp_s: float) -> StateVerdict:
        """After the contents were judged well-formed: stamp_rule.take_state (the stamp's order and gap,
        the safe set, the latch; the state held when used), then the verdict's detail and the latch."""
        t_last, unsafe = self.t_s, self._unsafe()
        outcome = self._take(stamp_s, self.record, unsafe is not None, self.fault is not None, self._rows)
        if outcome == stamp_rule.ACCEPTED:
            return ACCEPTED
        if outcome == stamp_rule.NOT_NEWER:
            return self._reject('not_newer', f'stamp {stamp_s:.9f} s repeats the last used state')
        if outcome == stamp_rule.STAMP_BACKWARDS:
            return self._reject('stamp_backwards', f'stamp {stamp_s:.9f} s is {t_last - stamp_s:.6g} s older '
                                f'than the last used state ({t_last:.9f} s)')
        if outcome == stamp_rule.OUTSIDE_SAFE_SET and unsafe is not None:
            if self.fault is None:
                self.fault, self.fault_detail = unsafe.reason, self.detail
            return unsafe
        if outcome == stamp_rule.FAULT_LATCHED:
            self.detail = f'fault {self.fault} latched ({self.fault_detail}): zero torque until re-armed'
            return VERDICTS['fault_latched']
        self.detail = (f'stamp jumped {stamp_s - t_last:.6g} s forward (> {self.max_gap_s:.6g} s): '
                       'treated as a stale gap, re-arming from this state')
        return VERDICTS['stamp_jump']

    # ------------------------------------------------------------------ node-side controls
    def clear_fault(self) -> str | None:
        """Leave the latched fault (the node's ~/rearm); returns why not, or None if cleared or none."""
        if self.fault is None:
            return None
        if self.record[LAST_UNSAFE]:
            return f'still outside the safe set: {self.detail}'
        self.fault, self.fault_detail = None, ''
        return None

    def forget_time(self) -> None:
        """After a stale gap (the node disarmed): the next valid state arms, whatever its stamp."""
        self.record[T_LAST_S] = -math.inf


_F8 = np.dtype(np.float64)


def _is_float64_vector(values) -> bool:
    """A plain float64 numpy vector (the fast path's decoded views): gathered by the compiled call."""
    return type(values) is np.ndarray and values.dtype == _F8 and values.ndim == 1


def stamp_s(stamp) -> float:
    """builtin_interfaces/Time -> seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
