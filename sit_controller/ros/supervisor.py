"""The controller node's life cycle as explicit states and transitions (pure: no rclpy import).

The node feeds events in and carries out the operations each one returns, in order:
    ZERO     publish the zero command (the safe output: the real FR3 floats, gravity compensated)
    DISARM   the law disarmed (its rate limiter forgets its history), then the zero command
    ARM      arm the law on the held state; the node reports back `arm_done(t_s)` or `arm_failed()`
    STEP     one law step on the held state, its command and telemetry published
    FORGET   the state judgement forgets the last stamp (the next valid state arms, whatever its stamp)

States (`mode`) and transitions (event -> operations; state_input.py gives the verdict actions):

    WAITING   no law running, no fault: start, stamp gap, arming refused
    ARMED     the law runs on every held state
    STALE     no fresh state for timeout_s: disarmed; diagnostics ERROR until the next arming
    FAULTED   one or more latched faults: zero until `rearm` clears all of them

    event                        WAITING / STALE          ARMED                  FAULTED
    state STEP                   held; tick               held; tick             held; DISARM
    state IGNORE                 ZERO                     (nothing: the last     ZERO
                                                          command is held)
    state RESTART (stamp gap)    DISARM; held; tick       DISARM -> WAITING;     held; DISARM
                                                          held; tick
    state FAULT (unsafe state)   DISARM -> FAULTED        DISARM -> FAULTED      DISARM (fault added)
    state ZERO (fault latched)   DISARM                   DISARM                 DISARM
    tick, no state held          ZERO                     ZERO                   ZERO
    tick, state held             ARM, STEP                STEP                   ZERO
    arm_done(t_s)                -> ARMED                 -                      -
    arm_failed                   ZERO, nothing held       -                      -
    timeout, state age > limit   DISARM, FORGET -> STALE  DISARM, FORGET -> STALE (nothing)
    exception (in a tick)        DISARM -> FAULTED        DISARM -> FAULTED      DISARM
    rearm                        ARM if a state is held   ARM (the limiter kept: u continuous)
                                 (else refused)
                                                                                 every fault cleared, ARM
                                                                                 (refused without a fresh
                                                                                 state or while the state
                                                                                 is unsafe)

"held": a valid state is held that the law may step on (cleared by DISARM, stale, a refused
arming). The tick follows every used state when `step_on_state` (loop_mode on_state); otherwise
(loop_mode timer) it is the node's timer. `arm_from_present` says whether an arming is a
re-arming (the law then starts its reference from the present posture) or the first one. Counters (a shared Counter):
stale_events, rearms_after_stale, rearms_service, faults_cleared, arm_failures, tick_exceptions.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from sit_controller.ros import state_input as verdicts

WAITING, ARMED, STALE, FAULTED = 'waiting', 'armed', 'stale', 'faulted'
ZERO, DISARM, ARM, STEP, FORGET = 'zero', 'disarm', 'arm', 'step', 'forget_time'
TICK_EXCEPTION = 'tick_exception'

Log = Callable[[str, str], None]     # (level 'info' | 'warn' | 'error', line)


class Supervisor:
    """State machine of the node; every event method returns the operations to carry out."""

    def __init__(self, timeout_s: float, log: Log, counts: Counter | None = None, step_on_state: bool = True):
        self.timeout_s = float(timeout_s)
        self.step_on_state = step_on_state
        self.mode = WAITING
        self.held = False                  # a valid state is held that the law may step on
        self.rx_ns: int | None = None      # node-clock reception time of the last fresh state (sim time may be 0)
        self.faults: dict[str, str] = {}   # latched fault -> detail, in the order they happened
        self.ever_armed = False
        self.counts = counts if counts is not None else Counter()
        self._log = log
        self._rearm_requested = False

    # ------------------------------------------------------------------ queries
    @property
    def armed(self) -> bool:
        return self.mode == ARMED

    @property
    def arm_from_present(self) -> bool:
        """Every arming after the first is a re-arming: the reference starts at the present posture."""
        return self.ever_armed

    def age_s(self, now_ns: int) -> float:
        """Age of the last fresh state on the node clock (inf before the first one)."""
        return float('inf') if self.rx_ns is None else (now_ns - self.rx_ns) * 1e-9

    def status(self) -> tuple[str, str]:
        """(level 'OK' | 'WARN' | 'ERROR', message) of the life cycle for /diagnostics."""
        if self.mode == FAULTED:
            first, detail = next(iter(self.faults.items()))
            more = f' (+ {", ".join(list(self.faults)[1:])})' if len(self.faults) > 1 else ''
            return 'ERROR', f'safety fault {first}{more}: zero torque until ~/rearm ({detail})'
        if self.mode == STALE:
            return 'ERROR', 'state stale: zero torque, disarmed'
        if self.mode == WAITING:
            return 'WARN', 'not armed: zero torque (waiting for a valid state)'
        return 'OK', 'armed'

    # ------------------------------------------------------------------ events
    def state(self, action: str, reason: str | None, detail: str, rx_ns: int) -> tuple[str, ...]:
        """A state judged by StateInput.check: its verdict's action and reason, its reception time."""
        if action == verdicts.IGNORE:
            return () if self.mode == ARMED else (ZERO,)
        self.rx_ns = rx_ns               # a used state (also an unsafe one: it is real and fresh)
        if action == verdicts.FAULT:
            self._latch(reason, detail)
            return (DISARM,)
        if action == verdicts.ZERO or self.mode == FAULTED:
            self.held = True             # ~/rearm arms from it
            return (DISARM,)
        ops: tuple[str, ...] = ()
        if action == verdicts.RESTART:
            ops = (DISARM,)
            if self.mode == ARMED:
                self.mode = WAITING
        elif action != verdicts.STEP:
            raise ValueError(f'unknown verdict action {action!r}')
        self.held = True
        return ops + self.tick() if self.step_on_state else ops

    def tick(self) -> tuple[str, ...]:
        """One control period (after a used state, or the node's timer in loop_mode timer)."""
        if not self.held or self.mode == FAULTED:
            return (ZERO,)
        if self.mode == ARMED:
            return (STEP,)
        return ARM, STEP

    def arm_done(self, t_s: float) -> None:
        """The law was armed at t_s (after an ARM)."""
        if self.mode == STALE:
            self.counts['rearms_after_stale'] += 1
            self._log('warn', f'fresh states again: re-armed at t = {t_s:.3f} s')
        if self._rearm_requested:
            self.counts['rearms_service'] += 1
            self._rearm_requested = False
        self.mode, self.ever_armed = ARMED, True

    def arm_failed(self) -> tuple[str, ...]:
        """The law refused to arm (ConfigError, logged by the node): zero, wait for the next state."""
        self.counts['arm_failures'] += 1
        self.held = self._rearm_requested = False
        if self.mode == ARMED:
            self.mode = WAITING
        return (DISARM,)

    def timeout(self, now_ns: int) -> tuple[str, ...]:
        """The periodic stale check: no fresh state for timeout_s while one was held."""
        if not self.held or self.mode == FAULTED:
            return ()
        age_s = self.age_s(now_ns)
        if age_s <= self.timeout_s:
            return ()
        self.counts['stale_events'] += 1
        self._log('error', f'state stale ({age_s * 1e3:.1f} ms > {self.timeout_s * 1e3:.1f} ms): '
                  'zero torque, disarmed; re-arming on the next fresh state')
        self.mode, self.held = STALE, False
        return DISARM, FORGET

    def exception(self, what: str) -> tuple[str, ...]:
        """A tick raised (decode, judgement, law, publishing): zero, latched until ~/rearm."""
        self.counts['tick_exceptions'] += 1
        self._latch(TICK_EXCEPTION, what)
        return (DISARM,)

    def rearm(self, now_ns: int, clear_state_fault: Callable[[], str | None]) -> tuple[tuple[str, ...], str]:
        """~/rearm: (operations, '') or ((), why refused). Clears every latched fault at once, once a
        fresh state is held and `clear_state_fault()` (the state judgement's own latch) agrees."""
        if self.faults:
            names = ', '.join(self.faults)
            why = 'no fresh state' if self.age_s(now_ns) > self.timeout_s else clear_state_fault()
            if why is not None:
                return (), f'fault {names} not cleared: {why}'
            self.counts['faults_cleared'] += len(self.faults)
            self._log('warn', f'fault {names} cleared by ~/rearm: re-arming from the present state')
            self.faults.clear()
            self.mode, self.held = WAITING, True
        if not self.held:
            return (), 'no fresh valid state to re-arm from'
        self._rearm_requested = True
        return (ARM,), ''

    # ------------------------------------------------------------------ internals
    def _latch(self, fault: str | None, detail: str) -> None:
        self.faults.setdefault(fault or 'unknown', detail)
        self.mode, self.held = FAULTED, False
