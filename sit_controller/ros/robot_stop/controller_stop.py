"""The controller node's stop of the robot at a latched fault and at its shutdown, and its start at ~/rearm
(the supervisor's STOP and START operations; `stop_at_shutdown`), over ros.robot_stop.forwarder_switch: requested from
the loop or the service, answered in the executor thread, logged and counted (robot_stops, robot_starts,
robot_switch_failures, robot_stop_unavailable); one switch at a time, a stop asked meanwhile sent after it.
A start's answer, whatever it is (a forwarder already active refuses it), calls `on_started` (the law then
arms); where no controller manager answers there is nothing to start, and it is called at once. Where none
answers a stop, the node's zero is the stop, and the log says what that does to a payload the robot does
not know.
"""
from __future__ import annotations

import time
from collections import Counter

from sit_controller.ros.robot_stop.forwarder_switch import ForwarderSwitch


class RobotStop:
    """The forwarder switch of one controller node; `locked` wraps its answer callback in the node's lock."""

    def __init__(self, node, controller_manager: str, controller_name: str, timeout_s: float, counts: Counter,
                 on_started, locked):
        self.switch = ForwarderSwitch(node, controller_manager, controller_name, timeout_s)
        self._logger, self._counts, self._on_started = node.get_logger(), counts, on_started
        self._answered = locked(self.answered)
        self.held = False                  # the last switch this node made stopped the robot
        self.stop_queued = False           # a stop asked while another switch was pending: sent on its answer
        self._shutting_down = False        # stop_at_shutdown: the usual end of a run, logged as such

    @property
    def pending(self) -> bool:
        """A switch was requested and its answer not yet read."""
        return self.switch.pending

    def stop(self) -> None:
        """A fault latched (after the zero): deactivate the forwarder. Asked while a switch is pending (a
        start at ~/rearm), the stop is sent when that one is answered, not lost: else a start answered after
        the fault would leave the robot running under a faulted controller's zero."""
        if self.switch.pending:
            self.stop_queued = True
            self._logger.warning('stopping the robot once the pending switch is answered')
            return
        self._request(activate=False)

    def stop_at_shutdown(self, spin_once) -> None:
        """The node's loop has ended (after its zero): a switch on its way answered first, then the forwarder
        deactivated and its answer awaited (switch_timeout_s at most each), so that the robot holds the arm
        once the node is gone (a robot this node stopped is left as it is). spin_once(timeout_s) spins the
        node (its executor thread has stopped)."""
        self._shutting_down = True
        self._await_answer(spin_once)
        if not self.held:
            self.stop()
            self._await_answer(spin_once)

    def _await_answer(self, spin_once) -> None:
        while self.pending:
            spin_once(0.01)
            self.answered()              # past the deadline: reported as unanswered

    def start(self) -> None:
        """~/rearm while not armed: activate the forwarder; on_started() on the answer (at once without one)."""
        if not self._request(activate=True):
            self._on_started()

    def _request(self, activate: bool) -> bool:
        """Send the switch; False (logged, counted) where no manager answers or a switch is pending."""
        switch = self.switch
        if switch.request(activate, time.monotonic_ns(), self._answered):
            verbs = ('starting', 'activating') if activate else ('stopping', 'deactivating')
            self._say(self._notice, f"{verbs[0]} the robot: {verbs[1]} '{switch.controller_name}' through "
                                    f"'{switch.service}'")
            return True
        if not activate:
            self._counts['robot_stop_unavailable'] += 1
            # (a stop is never refused for a pending switch: stop() queues it behind that one)
            self._say(self._alarm, f"no controller manager answers at '{switch.service}': the stop is the zero "
                                   "command (the arm floats in the robot's gravity compensation; a payload it does "
                                   'not know falls)')
        else:
            self._logger.warning(f"no controller manager answers at '{switch.service}' (or a switch is pending): "
                                 f"arming without starting the robot; '{switch.controller_name}' must be active "
                                 'for the law to move the arm')
        return False

    @property
    def _notice(self) -> str:
        """The level of a switch's request: a stop at shutdown is the usual end of a run, one level lower."""
        return 'info' if self._shutting_down else 'warning'

    @property
    def _alarm(self) -> str:
        """The level of a stop that did not happen (the zero is the stop) or a switch that failed."""
        return 'warning' if self._shutting_down else 'error'

    def _say(self, level: str, message: str) -> None:
        """message at level 'info', 'warning' or 'error', one logger call each: rclpy refuses a call site
        whose severity changes between calls (ValueError)."""
        if level == 'error':
            self._logger.error(message)
        elif level == 'warning':
            self._logger.warning(message)
        else:
            self._logger.info(message)

    def answered(self) -> None:
        """The manager's answer, or its timeout (the node polls this from its diagnostics timer)."""
        switch = self.switch
        activating = switch.activating
        outcome = switch.outcome(time.monotonic_ns())
        if outcome is None:
            return
        name = f"'{switch.controller_name}'"
        if outcome.ok:
            self.held = not activating
        if outcome.ok and activating:
            self._counts['robot_starts'] += 1
            self._logger.warning(f'robot started: {name} active, the law arms')
        elif outcome.ok and self._shutting_down:
            self._counts['robot_stops'] += 1
            self._logger.info(f'robot stopped at shutdown: {name} deactivated{outcome.already}, the robot holds '
                              'the arm')
        elif outcome.ok:
            self._counts['robot_stops'] += 1
            self._logger.error(f'robot stopped: {name} deactivated{outcome.already}, the robot holds the arm; '
                               '~/rearm starts it')
        elif activating and outcome.answered:      # e.g. already active
            self._logger.warning(f'switch_controller activating {name} refused: {outcome.message}')
        else:
            self._counts['robot_switch_failures'] += 1
            self._say(self._alarm, f"switch_controller {'activating' if activating else 'deactivating'} {name} "
                                   f'failed: {outcome.message}')
        if activating:
            self._on_started()
        if self.stop_queued:
            self.stop_queued = False
            if not self.held:
                self._request(activate=False)
