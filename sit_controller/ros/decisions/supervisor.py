"""The controller node's life cycle as explicit states and transitions (pure: no rclpy import).

The node feeds events in and carries out the operations each one returns, in order:
    ZERO     publish the zero command (the safe output: the real FR3 floats, gravity compensated)
    DISARM   the law disarmed (its rate limiter forgets its history), then the zero command
    ARM      arm the law on the held state; the node reports back `arm_done(t_s)` or `arm_failed()`
    STEP     one law step on the held state, its command and telemetry published
    FORGET   the state judgement forgets the last stamp (the next valid state arms, whatever its stamp)
    REPORT   publish /diagnostics now (a fault is reported at once, not at the next period)
    STOP     stop the robot (a fault has latched): the forwarder deactivated through the controller manager,
             the robot holds the arm (ros.robot_stop.forwarder_switch); the zero before it is the stop where
             none answers
    START    start the robot (~/rearm while not armed): the forwarder activated through the controller
             manager; the node reports back `started()` on its answer (at once where none answers), which
             arms on the held state: torque control and the law start together

States (`Mode`) and transitions (event -> `Operation`s; the state events are state_verdicts.Action):

    WAITING   no law running, no fault: start, stamp gap, arming refused, another commander
    ARMED     the law runs on every held state
    STALE     no fresh state for timeout_s: disarmed; diagnostics ERROR until the next arming
    FAULTED   one or more latched faults: zero until `rearm` clears all of them

    event                        WAITING / STALE          ARMED                  FAULTED
    state STEP                   held; tick               held; tick             held; DISARM
    state IGNORE                 ZERO                     (nothing: the last     ZERO
                                                          command is held)
    state RESTART (stamp gap)    DISARM; held; tick       DISARM -> WAITING;     held; DISARM
                                                          held; tick
    state FAULT (unsafe state)   DISARM, STOP -> FAULTED  DISARM, STOP -> FAULTED  DISARM (fault added)
    state ZERO (fault latched)   DISARM                   DISARM                 DISARM
    tick, no state held          ZERO                     ZERO                   ZERO
    tick, state held             ARM, STEP (ZERO while    STEP                   ZERO
                                 another commander)
    stepped, every tick in       -                        DISARM, STOP, REPORT   -
      breach for BREACH_FAULT_S                           -> FAULTED (arm_not_following)
    commanders_seen(others)      (no arming: ZERO)        DISARM, REPORT         (kept latched)
                                                          -> WAITING
    arm_done(t_s)                -> ARMED                 -                      -
    arm_failed                   DISARM, nothing held     DISARM -> WAITING      -
    timeout, state age > limit   DISARM, FORGET -> STALE  DISARM, FORGET -> STALE (nothing)
    exception (in a tick)        DISARM, STOP -> FAULTED  DISARM, STOP -> FAULTED  DISARM
    rearm (~/rearm)              START if a state is      ARM (limiter kept:     every fault cleared, START
                                 held (else refused)      u continuous), START   (refused: no fresh state,
                                                          (no wait)              the state still unsafe)
    started (START answered)     ARM if a state is held   -                      (nothing: a fault since)
    while START is unanswered, every tick is ZERO (no arming before the robot is started)
    rearm is refused in every state while another commander is seen.

"held": a valid state is held that the law may step on (cleared by DISARM, stale, a refused
arming). The tick follows every used state when `step_on_state` (loop_mode on_state); otherwise
(loop_mode timer) it is the node's timer. What an ARM or a DISARM does to the law (which arming
is a re-arming, when the command starts from zero) is ros.decisions.arming's.
Counters (a shared Counter): stale_events, rearms_after_stale, rearms_service, faults_cleared,
arm_failures, tick_exceptions, not_following_faults, foreign_commander_events.

An arm that does not follow the commands (the robot stopped by a communication_constraints_violation,
a stalled or dead forwarder, a blocked joint, a torque limit below the friction): the barrier's
|zeta| then rises to its floor and stays there, which the law never does while the arm follows
(no breach in any scenario of docs/comparison.md). Every tick in breach for BREACH_FAULT_S (20 ms)
of state time latches `arm_not_following`: zero, the robot stopped, ERROR reported at once; ~/rearm
starts the robot and re-arms from zero torque and the present posture. Another publisher on
the command topic (`commanders`): ERROR, zero, no arming while it lasts.
"""
from __future__ import annotations

import enum
from collections import Counter
from collections.abc import Callable

from sit_controller.contract.health import Level
from sit_controller.ros.decisions.state_verdicts import Action


class Mode(enum.StrEnum):
    """The supervisor's state (the table above)."""

    WAITING = 'waiting'
    ARMED = 'armed'
    STALE = 'stale'
    FAULTED = 'faulted'


class Operation(enum.StrEnum):
    """What the node carries out (the list above)."""

    ZERO = 'zero'
    DISARM = 'disarm'
    ARM = 'arm'
    STEP = 'step'
    FORGET = 'forget_time'
    REPORT = 'report'
    STOP = 'stop_robot'
    START = 'start_robot'


_STEP = (Operation.STEP,)
TICK_EXCEPTION, NOT_FOLLOWING = 'tick_exception', 'arm_not_following'
BREACH_FAULT_S = 0.02              # state time in breach (every tick of it) that latches arm_not_following


class Supervisor:
    """State machine of the node; every event method returns the operations to carry out."""

    def __init__(self, timeout_s: float, logger, counts: Counter | None = None, step_on_state: bool = True):
        """logger: has warning(line) and error(line) (the node's rclpy logger)."""
        self.timeout_s = float(timeout_s)
        self.step_on_state = step_on_state
        self.mode: Mode = Mode.WAITING
        self.held = False                  # a valid state is held that the law may step on
        self.rx_ns: int | None = None      # node-clock reception time of the last fresh state (sim time may be 0)
        self.faults: dict[str, str] = {}   # latched fault -> detail, in the order they happened
        self.counts = counts if counts is not None else Counter()
        self._logger = logger
        self._rearm_requested = False
        self.breach_since_s: float | None = None   # stamp of the first tick of the present breach run
        self.commanders = ''               # other publishers on the command topic ('' if none)
        self.starting = False              # a START (the robot's start at ~/rearm) is not yet answered

    # ------------------------------------------------------------------ queries
    @property
    def armed(self) -> bool:
        """Whether the controller commands (mode ARMED)."""
        return self.mode == Mode.ARMED

    @property
    def steps_every_state(self) -> bool:
        """Armed, and the tick follows every used state: a usual state is held and stepped at once, so the
        node may run that tick itself before telling `state` (ros.loop.good_path)."""
        return self.mode is Mode.ARMED and self.step_on_state

    def age_s(self, now_ns: int) -> float:
        """Age of the last fresh state on the node clock (inf before the first one)."""
        return float('inf') if self.rx_ns is None else (now_ns - self.rx_ns) * 1e-9

    def status(self) -> tuple[Level, str]:
        """(level, message) of the life cycle for /diagnostics."""
        if self.mode == Mode.FAULTED:
            first, detail = next(iter(self.faults.items()))
            more = f' (+ {", ".join(list(self.faults)[1:])})' if len(self.faults) > 1 else ''
            return Level.ERROR, f'safety fault {first}{more}: zero torque until ~/rearm ({detail})'
        if self.commanders:
            return Level.ERROR, f'another publisher on the command topic ({self.commanders}): zero torque, not arming'
        if self.mode == Mode.STALE:
            return Level.ERROR, 'state stale: zero torque, disarmed'
        if self.mode == Mode.WAITING:
            return Level.WARN, 'not armed: zero torque (waiting for a valid state)'
        return Level.OK, 'armed'

    # ------------------------------------------------------------------ events
    def state(self, action: Action, reason: str | None, detail: str, rx_ns: int) -> tuple[Operation, ...]:
        """A state judged by StateInput.check: its verdict's action and reason, its reception time."""
        if action is Action.STEP and self.mode is Mode.ARMED:     # the usual state (the 1 kHz path): held, ticked
            self.rx_ns, self.held = rx_ns, True
            return _STEP if self.step_on_state else ()
        if action == Action.IGNORE:
            return () if self.mode == Mode.ARMED else (Operation.ZERO,)
        self.rx_ns = rx_ns               # a used state (also an unsafe one: it is real and fresh)
        if action == Action.FAULT:
            return (Operation.DISARM,) + self._latch(reason, detail)
        if action == Action.ZERO or self.mode == Mode.FAULTED:
            self.held = True             # ~/rearm arms from it
            return (Operation.DISARM,)
        ops: tuple[Operation, ...] = ()
        if action == Action.RESTART:
            ops = (Operation.DISARM,)
            if self.mode == Mode.ARMED:
                self.mode = Mode.WAITING
        self.held = True
        return ops + self.tick() if self.step_on_state else ops

    def tick(self) -> tuple[Operation, ...]:
        """One control period (after a used state, or the node's timer in loop_mode timer)."""
        if not self.held or self.mode == Mode.FAULTED:
            return (Operation.ZERO,)
        if self.mode == Mode.ARMED:
            return _STEP
        if self.starting:
            return (Operation.ZERO,)
        return (Operation.ZERO,) if self.commanders else (Operation.ARM, Operation.STEP)

    def stepped(self, in_breach: bool, t_s: float, detail: str) -> tuple[Operation, ...]:
        """After a law step on the state stamped t_s: its breach flag (|zeta| at the barrier floor)."""
        if not in_breach:
            self.breach_since_s = None
            return ()
        if self.breach_since_s is None:
            self.breach_since_s = t_s
        if t_s - self.breach_since_s < BREACH_FAULT_S:
            return ()
        self.counts['not_following_faults'] += 1
        stop = self._latch(NOT_FOLLOWING, f'|zeta| at the barrier floor since t = {self.breach_since_s:.3f} s, '
                    f'{(t_s - self.breach_since_s) * 1e3:.0f} ms of state time ({detail}): the arm does not follow '
                    'the commands')
        self._logger.error(f'SAFETY FAULT ({NOT_FOLLOWING}): {self.faults[NOT_FOLLOWING]}; zero torque until ~/rearm')
        return Operation.DISARM, *stop, Operation.REPORT

    def commanders_seen(self, others: str) -> tuple[Operation, ...]:
        """The periodic count of the command topic's publishers: others ('' if none) besides this node."""
        was, self.commanders = self.commanders, others
        if others and not was:
            self.counts['foreign_commander_events'] += 1
            self._logger.error(f'another publisher on the command topic ({others}): zero torque, no arming '
                               'while it lasts')
            if self.mode == Mode.ARMED:
                self.mode = Mode.WAITING
                return Operation.DISARM, Operation.REPORT
            return (Operation.REPORT,)
        if was and not others:
            self._logger.warning('the command topic has no other publisher again: arming on the next valid state')
        return ()

    def arm_done(self, t_s: float) -> None:
        """The law was armed at t_s (after an ARM operation)."""
        if self.mode == Mode.STALE:
            self.counts['rearms_after_stale'] += 1
            self._logger.warning(f'fresh states again: re-armed at t = {t_s:.3f} s')
        if self._rearm_requested:
            self.counts['rearms_service'] += 1
            self._rearm_requested = False
        self.mode, self.breach_since_s = Mode.ARMED, None

    def arm_failed(self) -> tuple[Operation, ...]:
        """The law refused to arm (ConfigError, logged by the node): zero, wait for the next state."""
        self.counts['arm_failures'] += 1
        self.held = self._rearm_requested = False
        if self.mode == Mode.ARMED:
            self.mode = Mode.WAITING
        return (Operation.DISARM,)

    def timeout(self, now_ns: int) -> tuple[Operation, ...]:
        """The periodic stale check: no fresh state for timeout_s while one was held."""
        if not self.held or self.mode == Mode.FAULTED:
            return ()
        age_s = self.age_s(now_ns)
        if age_s <= self.timeout_s:
            return ()
        self.counts['stale_events'] += 1
        self._logger.error(f'state stale ({age_s * 1e3:.1f} ms > {self.timeout_s * 1e3:.1f} ms): '
                  'zero torque, disarmed; re-arming on the next fresh state')
        self.mode, self.held = Mode.STALE, False
        return Operation.DISARM, Operation.FORGET

    def exception(self, what: str) -> tuple[Operation, ...]:
        """A tick raised (decode, judgement, law, publishing): zero, latched until ~/rearm."""
        self.counts['tick_exceptions'] += 1
        return (Operation.DISARM,) + self._latch(TICK_EXCEPTION, what)

    def rearm(self, now_ns: int, clear_state_fault: Callable[[], str | None]) -> tuple[tuple[Operation, ...], str]:
        """~/rearm: (operations, '') or ((), why refused). Clears every latched fault at once, once a
        fresh state is held and `clear_state_fault()` (the state judgement's own latch) agrees."""
        if self.commanders:
            return (), f'another publisher on the command topic ({self.commanders})'
        if self.faults:
            names = ', '.join(self.faults)
            why = 'no fresh state' if self.age_s(now_ns) > self.timeout_s else clear_state_fault()
            if why is not None:
                return (), f'fault {names} not cleared: {why}'
            self.counts['faults_cleared'] += len(self.faults)
            self._logger.warning(f'fault {names} cleared by ~/rearm: re-arming from the present state')
            self.faults.clear()
            self.mode, self.held = Mode.WAITING, True
        if not self.held:
            return (), 'no fresh valid state to re-arm from'
        self._rearm_requested = True
        if self.mode == Mode.ARMED:              # the law goes on (u continuous); a held robot starts too
            return (Operation.ARM, Operation.START), ''
        self.starting = True
        return (Operation.START,), ''

    def started(self) -> tuple[Operation, ...]:
        """The robot's start (a START) answered, or nothing to start: arm on the held state."""
        if not self.starting:
            return ()
        self.starting = False
        if self.mode == Mode.FAULTED or not self.held or self.commanders:
            return ()
        return (Operation.ARM,)

    # ------------------------------------------------------------------ internals
    def _latch(self, fault: str | None, detail: str) -> tuple[Operation, ...]:
        """Add the fault; (STOP,) if it is the first one (the robot is stopped once per faulted spell)."""
        first = not self.faults
        self.faults.setdefault(fault or 'unknown', detail)
        self.mode, self.held = Mode.FAULTED, False
        return (Operation.STOP,) if first else ()
