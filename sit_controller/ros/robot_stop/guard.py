"""The command guard's rules, pure (no rclpy): when the controller's commands have stopped, and what the
guard then does; ros.command_guard wires them to the topic, the controller manager and /diagnostics.

Rules (times in ns of one monotonic clock, `command_timeout_s` = timeout_ns):
- `command(values, now_ns)`: one message on the command topic, judged as the forwarder judges it
  (sit_controller.contract.effort_command: joint_count finite values; anything else it drops, holding the
  previous command: counted `ignored`). A
  non-zero command sets the deadline now + timeout_ns and ends any zero repeats; a zero ends the watch
  (deadline None: a held zero is not the torque of a dead controller), except while zeros are still due
  (the guard's own zero, echoed back to it, does not end its repeats).
- `check(now_ns)`: past the deadline, the loss of commands starts: the forwarder is deactivated through
  the switch (`switch.request(False, ...)`, the deadline then the switch's); its answer ok: the robot is
  stopped (`controller_stops`), the watch ends. Where no manager answers (no service, a refusal, no answer
  within the switch's timeout) the fallback: ZERO_REPEATS zeros, timeout_ns apart (`zeros_commanded`
  once per loss), unless a non-zero command comes first.
- `status(...)`: the diagnostics' level, message and values.

The switch is anything with ForwarderSwitch's interface (pending, deadline_ns, service, request,
outcome); `publish_zero()` publishes one zero command; `wake()` wakes the guard's wait when the answer
comes; the logger is the node's (error()).
"""
from __future__ import annotations

from collections import Counter

import numpy as np

from sit_controller.contract.effort_command import command_fault
from sit_controller.contract.health import Level

ZERO_REPEATS = 10                  # zeros per loss of commands, command_timeout_s apart (idempotent: zero is held)
COUNTERS = ('commands', 'zero_commands_seen', 'ignored', 'controller_stops', 'zeros_commanded')
"""The guard's counters, each under its diagnostic key."""


class GuardRules:
    """The watch of one command topic (module docstring); `deadline_ns` is set while a non-zero command is
    held, a switch is pending or zeros are still due."""

    def __init__(self, timeout_ns: int, joint_count: int, topic: str, switch, logger, publish_zero, wake):
        self.timeout_ns, self.joint_count, self.topic = timeout_ns, joint_count, topic
        self.switch, self._logger, self._publish_zero, self._wake = switch, logger, publish_zero, wake
        self.deadline_ns: int | None = None
        self.zeros_due = 0                     # zeros still to publish for the present loss of commands
        self.last_command_ns = 0
        self.counts: Counter[str] = Counter()   # COUNTERS

    def command(self, values: np.ndarray | None, now_ns: int) -> None:
        """One message on the topic (None: unreadable), judged as the forwarder judges it."""
        if values is None or command_fault(values, self.joint_count) is not None:
            self.counts['ignored'] += 1           # the forwarder drops it and holds the previous command
            return
        if values.any():
            self.last_command_ns = now_ns
            self.counts['commands'] += 1
            self.zeros_due = 0
            self.deadline_ns = now_ns + self.timeout_ns
        else:
            self.counts['zero_commands_seen'] += 1
            if not self.zeros_due:                # a zero is held (the guard's own echo does not end its repeats)
                self.last_command_ns = now_ns
                self.deadline_ns = None

    def check(self, now_ns: int) -> None:
        """Past the deadline: the robot's stop through the controller manager; zero where it does not
        answer, ZERO_REPEATS times timeout_ns apart."""
        if self.switch.pending:
            self._finish_switch(now_ns)
            return
        if self.deadline_ns is None or now_ns < self.deadline_ns:
            return
        if not self.zeros_due:                    # the loss of commands starts now
            silence = f"no command on '{self.topic}' for {(now_ns - self.last_command_ns) * 1e-6:.1f} ms while a " \
                      'non-zero one was held'
            if self._request_stop(now_ns, silence):
                return
            self._start_zeros(f"{silence}; no controller manager answers at '{self.switch.service}'")
        self._publish_zero()
        self.zeros_due -= 1
        self.deadline_ns = now_ns + self.timeout_ns if self.zeros_due else None

    def _request_stop(self, now_ns: int, silence: str) -> bool:
        """Ask the controller manager to deactivate the forwarder; False if no service is there."""
        switch = self.switch
        if not switch.request(False, now_ns, self._wake):
            return False
        self.deadline_ns = switch.deadline_ns
        self._logger.error(f"{silence}: stopping the robot (deactivating '{switch.controller_name}' through "
                           f"'{switch.service}'; the forwarder holds the last command for ever)")
        return True

    def _finish_switch(self, now_ns: int) -> None:
        """The controller manager's answer: the robot stopped, or zero commanded (refused, no answer)."""
        outcome = self.switch.outcome(now_ns)
        if outcome is None:
            self.deadline_ns = self.switch.deadline_ns
            return
        if outcome.ok:
            self.deadline_ns = None
            self.counts['controller_stops'] += 1
            self._logger.error(f"robot stopped: '{self.switch.controller_name}' deactivated{outcome.already}, the "
                               "robot holds the arm; activate it again (switch_controller, or the controller's "
                               '~/rearm) before commanding')
            return
        self._start_zeros(f'switch_controller refused: {outcome.message}' if outcome.answered else outcome.message)
        self.check(now_ns)

    def _start_zeros(self, reason: str) -> None:
        """The zero fallback: ZERO_REPEATS zeros from now, logged with the reason."""
        self.zeros_due = ZERO_REPEATS
        self.deadline_ns = 0
        self.counts['zeros_commanded'] += 1
        self._logger.error(f'{reason}: zero commanded (the arm floats in the robot\'s gravity compensation; '
                           'a payload it does not know falls)')

    def status(self, now_ns: int, *, forwarders: int, publishers: int, manager_ready: bool) -> tuple[Level, str, dict]:
        """(level OK or WARN, message, values) of one diagnostics report: WARN after a stop (until the
        next watch), with no forwarder matched, or with no controller manager; else OK."""
        age_s = (now_ns - self.last_command_ns) * 1e-9 if self.last_command_ns else float('inf')
        values = {'watching': self.deadline_ns is not None, 'command_age_s': age_s,
                  'publishers': publishers, 'forwarders_matched': forwarders,
                  'controller_manager_ready': manager_ready,
                  'stop': 'switch_controller' if manager_ready else 'zero command',
                  **{key: self.counts[key] for key in COUNTERS}}
        stops, zeros = self.counts['controller_stops'], self.counts['zeros_commanded']
        if (stops or zeros) and self.deadline_ns is None:
            return Level.WARN, (f"commands stopped {stops + zeros} time(s): robot stopped {stops} time(s) "
                            f"('{self.switch.controller_name}' deactivated), zero commanded {zeros} time(s)"), values
        if not forwarders:
            return Level.WARN, f"no subscriber of '{self.topic}' matched: a zero would reach no forwarder", values
        if not manager_ready:
            return Level.WARN, (f"no controller manager answers at '{self.switch.service}': the stop would be a zero "
                            'command (the arm floats; a payload the robot does not know falls)'), values
        return Level.OK, 'watching' if self.deadline_ns else 'no non-zero command held', values
