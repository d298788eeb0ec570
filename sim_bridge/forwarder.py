"""The robot side of the command path, without ROS: what franka_ros2's effort forwarder
(`effort_controllers/JointGroupEffortController`) and libfranka decide about a command before the
plant sees it.

Rules (one `Forwarder`, driven by the bridge node; its lock serialises the calls):
- `command(values)`: a command is judged on arrival. Discarded while the controller is inactive;
  of the wrong size: rejected (by default `wrong_size_deactivates`, as controller_manager does on Jazzy
  when the forwarder's update() returns ERROR: the controller goes inactive); with NaN/Inf: dropped;
  while the robot is in a reflex: refused. Otherwise it replaces the held command. The size and
  finiteness rule is sit_controller.contract.effort_command's (the command guard judges by it too).
- `tick(position_rad)` once per plant step returns the torque to apply: the last accepted command,
  held for ever (zero before the first one, after activation and after a reflex). With
  `comms_loss_ticks` set (bare libfranka), that many consecutive ticks without a new command once
  commands have started put the robot in a reflex (communication_constraints_violation: zero,
  commands refused) until `recover()`; `reflex(error)` stops it the same way for another reason
  (the bridge's joint_velocity_violation).
- `activate()` / `deactivate()`: the controller's state; deactivating writes zero, activating
  starts from zero and waits for a new command. `active=False` at construction is the forwarder
  spawned inactive (ros2_control jazzy, controller_manager/spawner.py `--inactive`: loaded and
  configured, not activated): the robot is stopped until the first activate().
- Counted per tick: `held_nonzero_ticks`, the ticks in a row a non-zero command was applied without
  a new one (`_last` the run a new command ended, `_max` the longest); the drift
  `drift_since_nonzero_command_rad` = max over the `ticks_since_nonzero_command` ticks since tick k0
  of max_i |q_i(k) - q_i(k0)|, k0 the tick that applied the last new non-zero command; over the same
  ticks, per joint, the range [min q_i, max q_i] and max |dq_i| (when tick() is given the velocity).
"""
from __future__ import annotations

from collections import Counter
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from sit_controller.contract.effort_command import CommandFault, command_fault
from sit_controller.contract.health import Level
from sit_controller.core.joint_vectors import any_nonzero, extend_envelope


class ControllerState(StrEnum):
    """controller_manager's state of the forwarder."""
    ACTIVE = 'active'
    INACTIVE = 'inactive'


class RobotMode(StrEnum):
    """libfranka's robot mode, as far as the forwarder sees it: moving under torque, or stopped by a reflex."""
    MOVE = 'move'
    REFLEX = 'reflex'


class RobotError(StrEnum):
    """The libfranka error (franka_msgs/Errors flag) that put the robot in a reflex."""
    COMMUNICATION_CONSTRAINTS_VIOLATION = 'communication_constraints_violation'
    JOINT_VELOCITY_VIOLATION = 'joint_velocity_violation'


_REFLEX_COUNTER = {RobotError.COMMUNICATION_CONSTRAINTS_VIOLATION: 'comms_violations',
                   RobotError.JOINT_VELOCITY_VIOLATION: 'velocity_violations'}


class CommandVerdict(StrEnum):
    """What happened to one command; the value is the counter it increments."""
    ACCEPTED = 'commands_accepted'
    REJECTED_INACTIVE = 'rejected_while_inactive'
    REJECTED_WRONG_SIZE = 'rejected_wrong_size'
    DROPPED_NON_FINITE = 'dropped_non_finite'
    REJECTED_WHILE_STOPPED = 'rejected_while_stopped'


COUNTERS = tuple(v.value for v in CommandVerdict) + (*_REFLEX_COUNTER.values(), 'deactivations')
"""The forwarder's counters, each under its diagnostic key."""
_COUNTER_OF = {verdict: verdict.value for verdict in CommandVerdict}   # Enum.value is slow at 1 kHz
_VERDICT_OF_FAULT = {CommandFault.WRONG_SIZE: CommandVerdict.REJECTED_WRONG_SIZE,
                     CommandFault.NON_FINITE: CommandVerdict.DROPPED_NON_FINITE}


class TickVerdict(StrEnum):
    """What one tick saw of the command stream."""
    IDLE = 'idle'              # no command expected: none yet (since start, activation, recovery), or stopped
    ANSWERED = 'answered'      # a new command since the last tick
    MISSED = 'missed'          # none: the held command is applied again
    REFLEX = 'reflex'          # a miss that reached comms_loss_ticks: the robot stopped on this tick


class Tick(NamedTuple):
    """One tick's result: the torque to apply (the forwarder's buffer: read it before the next call,
    never write it), the verdict, and the consecutive misses (ANSWERED: the run of misses it ended)."""
    torque_nm: np.ndarray
    verdict: TickVerdict
    missed_ticks: int


class Forwarder:
    """The forwarder and the robot's command rules (module docstring)."""

    def __init__(self, initial_position_rad, comms_loss_ticks: int | None = None,
                 wrong_size_deactivates: bool = True, active: bool = True):
        q0 = np.array(initial_position_rad, dtype=float)
        self.comms_loss_ticks = comms_loss_ticks
        self.wrong_size_deactivates = wrong_size_deactivates
        self.state = ControllerState.ACTIVE if active else ControllerState.INACTIVE
        self.robot_mode = RobotMode.MOVE
        self.current_error: RobotError | None = None   # set in a reflex
        self.counts: Counter[str] = Counter()   # CommandVerdict values, reflex counters, deactivations
        self._held_nm = np.zeros(q0.size)   # applied on every tick until a new command is accepted
        self.commanded = False               # a command was accepted since start, activation or recovery
        self.new_command = False             # one was accepted since the last tick
        self.consecutive_missed = 0
        self.held_nonzero_ticks = 0
        self.held_nonzero_ticks_max = 0
        self.held_nonzero_ticks_last = 0
        self.ticks_since_nonzero_command = 0
        self.drift_since_nonzero_command_rad = 0.0
        self._q_nonzero_command_rad = q0      # q where the last non-zero command began (at start: q0)
        self._no_velocity = np.zeros(q0.size)   # tick() without a velocity: the speeds stay as they are
        self.q_min_since_nonzero_command_rad = q0.copy()
        self.q_max_since_nonzero_command_rad = q0.copy()
        self.speed_max_since_nonzero_command_rad_s = np.zeros(q0.size)

    @property
    def stopped(self) -> bool:
        """Whether a reflex holds the robot (zero torque until recover())."""
        return self.robot_mode is RobotMode.REFLEX

    @property
    def expecting_commands(self) -> bool:
        """Whether a missing command counts as a miss: the controller is active, has commanded, no reflex."""
        return self.commanded and self.state is ControllerState.ACTIVE and not self.stopped

    def command(self, values) -> CommandVerdict:
        """Judge one command (`None`: unreadable, judged as the wrong size); apply the verdict."""
        verdict = self._judge(values)
        self.counts[_COUNTER_OF[verdict]] += 1
        if verdict is CommandVerdict.ACCEPTED:
            self._held_nm[:] = values
            self.commanded = self.new_command = True
        elif verdict is CommandVerdict.REJECTED_WRONG_SIZE and self.wrong_size_deactivates:
            self.deactivate()
        return verdict

    def _judge(self, values) -> CommandVerdict:
        if self.state is ControllerState.INACTIVE:
            return CommandVerdict.REJECTED_INACTIVE
        fault = command_fault(values, self._held_nm.size)      # the forwarder's accept rule
        if fault is not None:
            return _VERDICT_OF_FAULT[fault]
        if self.stopped:
            return CommandVerdict.REJECTED_WHILE_STOPPED
        return CommandVerdict.ACCEPTED

    def tick(self, position_rad: np.ndarray, velocity_rad_s: np.ndarray | None = None) -> Tick:
        """Close the interval since the last tick at the true position q(k) (and velocity dq(k)) and
        return the torque for the step from k: the held command, or zero if this tick's miss stopped the robot."""
        verdict = self._tick_verdict()
        if verdict is TickVerdict.MISSED:
            self.consecutive_missed += 1
            if self.comms_loss_ticks is not None and self.consecutive_missed >= self.comms_loss_ticks:
                verdict = TickVerdict.REFLEX
                self.reflex(RobotError.COMMUNICATION_CONSTRAINTS_VIOLATION)
        missed_ticks = self.consecutive_missed
        if verdict is TickVerdict.ANSWERED:
            self.consecutive_missed = 0
        self._count_held(self.new_command, position_rad, velocity_rad_s)
        self.new_command = False
        return Tick(self._held_nm, verdict, missed_ticks)

    def _tick_verdict(self) -> TickVerdict:
        if not self.expecting_commands:
            return TickVerdict.IDLE
        return TickVerdict.ANSWERED if self.new_command else TickVerdict.MISSED

    def _count_held(self, new_command: bool, position_rad: np.ndarray, velocity_rad_s) -> None:
        """held_nonzero_ticks and the drift since the last new non-zero command (module docstring)."""
        nonzero = any_nonzero(self._held_nm)
        if new_command or not nonzero:
            if self.held_nonzero_ticks:
                self.held_nonzero_ticks_last = self.held_nonzero_ticks
            self.held_nonzero_ticks = 0
        else:
            self.held_nonzero_ticks += 1
            self.held_nonzero_ticks_max = max(self.held_nonzero_ticks_max, self.held_nonzero_ticks)
        if new_command and nonzero:
            for buffer in (self._q_nonzero_command_rad, self.q_min_since_nonzero_command_rad,
                           self.q_max_since_nonzero_command_rad):
                np.copyto(buffer, position_rad)
            self.speed_max_since_nonzero_command_rad_s.fill(0.0)
            self.ticks_since_nonzero_command = 0
            self.drift_since_nonzero_command_rad = 0.0
            return
        self.ticks_since_nonzero_command += 1
        drift = extend_envelope(position_rad, self._no_velocity if velocity_rad_s is None else velocity_rad_s,
                                self._q_nonzero_command_rad, self.q_min_since_nonzero_command_rad,
                                self.q_max_since_nonzero_command_rad, self.speed_max_since_nonzero_command_rad_s)
        self.drift_since_nonzero_command_rad = max(self.drift_since_nonzero_command_rad, drift)

    def reflex(self, error: RobotError) -> bool:
        """The robot stops for `error`: zero held, commands refused until recover(). False (nothing
        changes) if it is already in a reflex."""
        if self.stopped:
            return False
        self.robot_mode = RobotMode.REFLEX
        self.current_error = error
        self.counts[_REFLEX_COUNTER[error]] += 1
        self._held_nm[:] = 0.0
        return True

    def recover(self) -> bool:
        """Leave a reflex (libfranka's automatic error recovery): zero held, commands accepted again,
        none expected until the next one. False if there was no reflex to leave."""
        if not self.stopped:
            return False
        self.robot_mode = RobotMode.MOVE
        self.current_error = None
        self._restart_from_zero()
        return True

    def activate(self) -> None:
        """The controller goes active: torque from zero until its first new command."""
        self.state = ControllerState.ACTIVE
        self._restart_from_zero()

    def deactivate(self) -> None:
        """The controller goes inactive: it writes zero, and commands are discarded until activate()."""
        if self.state is ControllerState.ACTIVE:
            self.counts['deactivations'] += 1
        self.state = ControllerState.INACTIVE
        self._restart_from_zero()

    def _restart_from_zero(self) -> None:
        self._held_nm[:] = 0.0
        self.commanded = self.new_command = False
        self.consecutive_missed = 0

    def health(self, missed_ticks_error: int | None) -> tuple[Level, str]:
        """ERROR in a reflex; with missed_ticks_error set (misses judged: a dead controller's command
        is held), ERROR from that many consecutive misses, WARN from one; WARN once a command was
        dropped or rejected; else OK."""
        missed = self.consecutive_missed
        if self.stopped:
            return Level.ERROR, self.current_error.value
        if missed_ticks_error is not None and missed >= missed_ticks_error:
            return Level.ERROR, (f'no command for the last {missed} states: stepping with the held command '
                                  'once every lockstep_timeout_s')
        if missed_ticks_error is not None and missed:
            return Level.WARN, f'{missed} states unanswered: stepped with the held command'
        if any(self.counts[verdict.value] for verdict in (CommandVerdict.DROPPED_NON_FINITE,
                                                          CommandVerdict.REJECTED_WRONG_SIZE)):
            return Level.WARN, 'bad commands were dropped or rejected'
        return Level.OK, 'running'

    def status(self) -> dict:
        """The forwarder's figures under the bridge's diagnostic keys."""
        return {'controller_state': self.state.value, 'commanded': self.commanded,
                'comms_violation': self.current_error is RobotError.COMMUNICATION_CONSTRAINTS_VIOLATION,
                'current_error': self.current_error.value if self.stopped else '',
                'consecutive_missed_ticks': self.consecutive_missed,
                'held_nonzero_ticks': self.held_nonzero_ticks, 'held_nonzero_ticks_max': self.held_nonzero_ticks_max,
                'held_nonzero_ticks_last': self.held_nonzero_ticks_last,
                'ticks_since_nonzero_command': self.ticks_since_nonzero_command,
                'drift_since_nonzero_command_rad': self.drift_since_nonzero_command_rad,
                'held_command_nm': [round(v, 6) for v in self._held_nm.tolist()],
                **{key: [round(v, 6) for v in getattr(self, key).tolist()]
                   for key in ('q_min_since_nonzero_command_rad', 'q_max_since_nonzero_command_rad',
                               'speed_max_since_nonzero_command_rad_s')},
                **{key: self.counts[key] for key in COUNTERS}}
