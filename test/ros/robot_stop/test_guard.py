"""ros.robot_stop.guard's rules without a ROS context: a scripted switch (the controller manager's answers
the test gives), a list for the zeros published, a list for the log lines, a clock in ns."""
import numpy as np
import pytest

from sit_controller.contract.topics import COMMAND_TOPIC
from sit_controller.models import JOINT_NAMES
from sit_controller.ros.robot_stop.forwarder_switch import SwitchOutcome
from sit_controller.ros.robot_stop.guard import COUNTERS, ZERO_REPEATS, GuardRules

TIMEOUT_NS = 10_000_000
SWITCH_TIMEOUT_NS = 100_000_000
T0_NS = 1_000_000_000
COMMAND = np.full(len(JOINT_NAMES), 0.5)
ZERO = np.zeros(len(JOINT_NAMES))


class ScriptedSwitch:
    """ForwarderSwitch's interface: `ready` says whether a manager answers; `answer` is the outcome the
    next outcome() returns once given (None: not yet answered)."""

    service = '/controller_manager/switch_controller'
    controller_name = 'effort_controller'

    def __init__(self, ready: bool):
        self.ready, self.requests, self.answer = ready, [], None
        self.deadline_ns = None

    @property
    def pending(self) -> bool:
        return self.deadline_ns is not None

    def request(self, activate, now_ns, on_answer=None):
        if self.pending or not self.ready:
            return False
        self.requests.append(activate)
        self.deadline_ns = now_ns + SWITCH_TIMEOUT_NS
        return True

    def outcome(self, now_ns):
        if self.deadline_ns is None or (self.answer is None and now_ns < self.deadline_ns):
            return None
        answer = self.answer or SwitchOutcome(False, False, 'no answer')
        self.deadline_ns, self.answer = None, None
        return answer


class Lines:
    def __init__(self):
        self.errors = []

    def error(self, line):
        self.errors.append(line)


def guard(manager_ready: bool):
    switch, logger, zeros = ScriptedSwitch(manager_ready), Lines(), []
    rules = GuardRules(TIMEOUT_NS, len(JOINT_NAMES), COMMAND_TOPIC, switch, logger,
                       lambda: zeros.append(True), lambda: None)
    return rules, switch, logger, zeros


def test_a_command_within_the_timeout_leaves_the_robot_alone():
    rules, switch, _, zeros = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS - 1)
    assert switch.requests == [] and zeros == [] and rules.deadline_ns == T0_NS + TIMEOUT_NS


def test_silence_after_a_non_zero_command_deactivates_the_forwarder():
    rules, switch, logger, zeros = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS)
    assert switch.requests == [False] and zeros == [] and rules.deadline_ns == switch.deadline_ns
    assert 'stopping the robot' in logger.errors[-1]


def test_an_ok_answer_is_a_robot_stop_that_ends_the_watch():
    rules, switch, logger, zeros = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS)
    switch.answer = SwitchOutcome(True, True, '')
    rules.check(T0_NS + TIMEOUT_NS + 1)
    assert rules.counts['controller_stops'] == 1 and rules.counts['zeros_commanded'] == 0
    assert rules.deadline_ns is None and zeros == [] and 'robot stopped' in logger.errors[-1]


@pytest.mark.parametrize('answer', [SwitchOutcome(False, True, 'unknown controller'), None])
def test_a_refusal_or_no_answer_falls_back_to_the_zero(answer):
    rules, switch, logger, zeros = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS)
    switch.answer = answer
    t_ns = T0_NS + TIMEOUT_NS + (1 if answer else SWITCH_TIMEOUT_NS)
    rules.check(t_ns)
    assert zeros == [True] and rules.zeros_due == ZERO_REPEATS - 1 and rules.deadline_ns == t_ns + TIMEOUT_NS
    assert rules.counts['zeros_commanded'] == 1 and rules.counts['controller_stops'] == 0
    assert ('refused: unknown controller' if answer else 'no answer') in logger.errors[-1]


def test_without_a_manager_the_zero_is_repeated_through_its_own_echo():
    rules, switch, logger, zeros = guard(manager_ready=False)
    rules.command(COMMAND, T0_NS)
    t_ns = T0_NS
    for _ in range(ZERO_REPEATS + 2):
        t_ns += TIMEOUT_NS
        rules.check(t_ns)
        rules.command(ZERO, t_ns)                # the echo of its own zero
    assert zeros == [True] * ZERO_REPEATS and rules.deadline_ns is None and switch.requests == []
    assert rules.counts['zeros_commanded'] == 1 and "no controller manager answers at" in logger.errors[0]


def test_a_non_zero_command_restarts_the_watch_over_the_zero_repeats():
    rules, _, _, zeros = guard(manager_ready=False)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS)
    rules.command(COMMAND, T0_NS + TIMEOUT_NS + 1)
    assert zeros == [True] and rules.zeros_due == 0 and rules.deadline_ns == T0_NS + 2 * TIMEOUT_NS + 1


def test_a_zero_command_ends_the_watch():
    rules, switch, _, zeros = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.command(ZERO, T0_NS + 1)
    rules.check(T0_NS + 10 * TIMEOUT_NS)
    assert rules.deadline_ns is None and switch.requests == [] and zeros == []
    assert rules.counts['zero_commands_seen'] == 1 and rules.last_command_ns == T0_NS + 1


@pytest.mark.parametrize('values', [None, np.full(len(JOINT_NAMES) - 1, 0.5),
                                    np.array([np.nan] + [0.5] * (len(JOINT_NAMES) - 1))])
def test_a_command_the_forwarder_would_drop_is_ignored(values):
    rules, _, _, _ = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.command(values, T0_NS + 5)
    assert rules.counts['ignored'] == 1 and rules.deadline_ns == T0_NS + TIMEOUT_NS
    assert rules.last_command_ns == T0_NS


def test_the_status_warns_after_a_stop_until_the_next_watch():
    rules, switch, _, _ = guard(manager_ready=True)
    rules.command(COMMAND, T0_NS)
    rules.check(T0_NS + TIMEOUT_NS)
    switch.answer = SwitchOutcome(True, True, '')
    rules.check(T0_NS + TIMEOUT_NS + 1)
    level, message, values = rules.status(T0_NS + 2 * TIMEOUT_NS, forwarders=1, publishers=2, manager_ready=True)
    assert level == 'WARN' and 'robot stopped 1 time(s)' in message
    assert values['controller_stops'] == 1 and set(COUNTERS) <= set(values)
    rules.command(COMMAND, T0_NS + 3 * TIMEOUT_NS)
    level, message, values = rules.status(T0_NS + 3 * TIMEOUT_NS, forwarders=1, publishers=2, manager_ready=True)
    assert (level, message, values['watching']) == ('OK', 'watching', True)


@pytest.mark.parametrize(('forwarders', 'manager_ready', 'words'),
                         [(0, True, 'a zero would reach no forwarder'), (1, False, 'the stop would be a zero')])
def test_the_status_warns_where_the_stop_could_not_act(forwarders, manager_ready, words):
    rules, _, _, _ = guard(manager_ready)
    level, message, values = rules.status(T0_NS, forwarders=forwarders, publishers=1, manager_ready=manager_ready)
    assert level == 'WARN' and words in message
    assert values['stop'] == ('switch_controller' if manager_ready else 'zero command')
    assert values['command_age_s'] == float('inf')
