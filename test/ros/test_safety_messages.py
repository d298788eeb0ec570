"""Bad JointState messages against the running controller node: each gets its reaction (ignored and
the last command held / zero and re-armed / zero and latched until ~/rearm), a counter in
/diagnostics and a log line naming the problem. One node per test; messages are published one at a
time, each after the previous one was seen (the state subscription may keep only the latest message)."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from sit_controller.ros.loop import telemetry

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, JOINTS, TELEMETRY, ZERO, diagnostics_values, joint_state, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sit_controller.ros.controller_node'
Q_OFF = list(HOME_Q)
Q_OFF[1] += 0.005
DQ = [0.0] * len(JOINTS)


def replace(values, i, value):
    values = list(values)
    values[i] = value
    return values


IGNORED = {   # reason -> message builder(last good stamp)
    'missing_joints': lambda t: joint_state(t + 0.0005, Q_OFF[:6], DQ[:6], JOINTS[:6]),
    'duplicate_joints': lambda t: joint_state(t + 0.0005, Q_OFF + [0.0], DQ + [0.0], JOINTS + ['fr3_joint2']),
    'position_length': lambda t: joint_state(t + 0.0005, Q_OFF[:4], DQ),
    'velocity_missing': lambda t: joint_state(t + 0.0005, Q_OFF, []),
    'velocity_length': lambda t: joint_state(t + 0.0005, Q_OFF, DQ[:5]),
    'non_finite': lambda t: joint_state(t + 0.0005, replace(Q_OFF, 2, math.nan), DQ),
    'not_newer': lambda t: joint_state(t, replace(Q_OFF, 0, 0.3), DQ),
    'stamp_backwards': lambda t: joint_state(t - 0.004, replace(Q_OFF, 0, 0.3), DQ),
}
IGNORED_INF = lambda t: joint_state(t + 0.0005, Q_OFF, replace(DQ, 5, -math.inf))


class Session:
    """One controller node on a held posture, armed by 20 good states: `t` is the last stamp sent,
    `good` the stamps of the good ones, `send_good()` sends the next and waits for its answer."""

    def __init__(self, ros_domain):
        _, start, probe = ros_domain
        self.probe = probe
        self.commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
        self.rows = probe.collect(Float64MultiArray, TELEMETRY)
        self._diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
        self.pub = probe.publisher(JointState, STATE_TOPIC)
        self.node = start(MODULE, ['--params-file', str(CONTROLLER_PARAMS), '-p', 'reference.type:=hold',
                                   '-p', 'tbg.T_s:=[0.05]', '-p', 'state_timeout_s:=5.0',
                                   '-p', 'diagnostics_period_s:=0.1'], 'controller')
        # matched both ways (discovery is one-sided for a while: a lone state sent before is lost)
        assert wait_for(lambda: self.pub.get_subscription_count() >= 1
                        and int(self.status().get('state_publishers', 0)) >= 1), self.node.log()
        self.t = 1.0
        self.good: list[float] = []
        for _ in range(20):
            self.send_good()
        assert abs(self.commands[-1].data[1]) > 0.0

    def status(self) -> dict:
        return diagnostics_values(self._diagnostics, 'sit_controller')

    def answered(self, t: float) -> bool:
        return any(abs(telemetry.unpack(r.data)['t_s'] - t) < 1e-7 for r in self.rows)

    def send_good(self, position=Q_OFF, velocity=DQ) -> None:
        self.t += 0.001
        self.good.append(self.t)
        self.pub.publish(joint_state(self.t, position, velocity))
        t = self.t
        assert wait_for(lambda: self.answered(t)), self.node.log()


def test_an_ignored_state_is_counted_in_the_log_holding_the_last_command(ros_domain):
    session = Session(ros_domain)
    status, log = session.status, session.node.log
    expected: dict[str, int] = {}
    for reason, build in list(IGNORED.items()) + [('non_finite', IGNORED_INF)]:
        key = f'invalid_{reason}' if reason != 'not_newer' else 'not_newer'
        expected[key] = expected.get(key, 0) + 1
        session.pub.publish(build(session.t))
        assert wait_for(lambda key=key: int(status().get(key, -1)) == expected[key]), (reason, status())
        session.send_good()
    stamps = [telemetry.unpack(r.data)['t_s'] for r in session.rows]
    assert len(stamps) == len(session.good)
    assert all(abs(a - b) < 1e-7 for a, b in zip(stamps, session.good, strict=True))
    assert len(session.commands) == len(session.good)    # no extra command, no zero: the last one is held
    assert all(int(status().get(k, -1)) == v for k, v in expected.items())
    for reason in IGNORED:
        assert f'state ignored ({reason})' in log(), reason
    assert 'fr3_joint7' in log()            # missing_joints names the missing joint


def test_a_forward_stamp_jump_commands_zero_then_rearms_from_that_state(ros_domain):
    session = Session(ros_domain)
    n_commands = len(session.commands)
    session.t += 10.0                       # > state_timeout_s
    t = session.t
    session.pub.publish(joint_state(t, Q_OFF, DQ))
    assert wait_for(lambda: session.answered(t))
    assert list(session.commands[n_commands].data) == ZERO                       # zero first
    row = telemetry.unpack(session.rows[-1].data)
    assert row['t_since_arming_s'] == 0.0 and all(u == 0.0 for u in row['u'])   # fresh generators, no jump
    assert wait_for(lambda: int(session.status().get('invalid_stamp_jump', 0)) == 1)
    assert 'state gap (stamp_jump)' in session.node.log()


@pytest.mark.parametrize(('reason', 'position', 'velocity'), [
    ('position_outside_limits', replace(Q_OFF, 3, -0.05), DQ),
    ('velocity_absurd', Q_OFF, replace(DQ, 0, 5.5))])
def test_a_state_outside_the_safe_set_latches_zero_until_rearmed_from_a_safe_state(ros_domain, reason, position,
                                                                                    velocity):
    session = Session(ros_domain)
    status, commands, rows, probe = session.status, session.commands, session.rows, session.probe
    n_rows = len(rows)
    session.t += 0.001
    session.pub.publish(joint_state(session.t, position, velocity))
    assert wait_for(lambda: list(commands[-1].data) == ZERO), reason
    assert wait_for(lambda: status().get('fault') == reason and status()['_level'] == 2), status()
    assert 'zero torque until ~/rearm' in status()['_message']
    # safe states while latched: answered with zero, no control tick
    n_commands = len(commands)
    for k in range(1, 4):
        session.t += 0.001
        session.pub.publish(joint_state(session.t, Q_OFF, DQ))
        assert wait_for(lambda n=n_commands + k: len(commands) >= n)
    assert all(list(c.data) == ZERO for c in commands[n_commands:]) and len(rows) == n_rows
    # ~/rearm refused while the latest state is outside, accepted from a safe one
    session.t += 0.001
    session.pub.publish(joint_state(session.t, position, velocity))
    assert wait_for(lambda: len(commands) >= n_commands + 4)
    response = probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
    assert not response.success and 'still outside' in response.message
    session.t += 0.001
    session.pub.publish(joint_state(session.t, Q_OFF, DQ))
    assert wait_for(lambda: len(commands) >= n_commands + 5)
    response = probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
    assert response.success, response.message
    session.send_good()
    assert telemetry.unpack(rows[-1].data)['t_since_arming_s'] > 0.0       # armed again, controlling
    assert f'SAFETY FAULT ({reason})' in session.node.log()
    assert wait_for(lambda: status().get('fault') == '' and int(status().get(f'invalid_{reason}', 0)) >= 2)
    assert wait_for(lambda: int(status().get('faults_cleared', 0)) == 1)
    assert int(status()['states_while_faulted']) >= 3
