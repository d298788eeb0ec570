"""The controller node over ROS: zero torque until armed, joints by name, live retuning, stale
state, shutdown on SIGINT/SIGTERM (zero, then the robot stopped), a bad parameter file refused.
Nodes are subprocesses."""
import signal

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC
from sit_controller.core.params_file import read_node_parameters
from sit_controller.ros.loop import telemetry

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, JOINTS, TELEMETRY, ZERO, StateFeeder, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sit_controller.ros.controller_node'
OFFSET_RAD = 0.005      # on joint 2 only: zeta_2 = K e = 0.125 < omega, every other zeta is exactly 0
Q_OFF = list(HOME_Q)
Q_OFF[1] += OFFSET_RAD
# hold the home posture, generators done after 50 ms: then zeta is constant for a constant state
HOLD = ['-p', 'reference.type:=hold', '-p', 'tbg.T_s:=[0.05]']


def start_controller(start, *extra):
    return start(MODULE, ['--params-file', str(CONTROLLER_PARAMS), *HOLD, *extra], 'controller')


def rho_seen(row) -> float:
    """rho recovered from telemetry: a_gain = rho |zeta| / (omega - |zeta|) (no breach)."""
    t = telemetry.unpack(row)
    return t['a_gain'] * t['barrier_margin'] / t['zeta_norm']


def test_zero_until_armed_then_commands_in_joint_order_matched_by_name(ros_domain):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    start_controller(start, '-p', 'arm_prefix:=left_', '-p', 'diagnostics_period_s:=0.1')
    # states missing fr3_joint7: invalid, answered with zero torque while not armed
    bad = StateFeeder(probe, HOME_Q[:6], names=JOINTS[:6], prefix='left_')
    assert wait_for(lambda: len(commands) >= 5), 'no answer to invalid states'
    bad.stop()
    assert all(list(c.data) == ZERO for c in commands)
    # valid states with the prefix, in reversed order: armed, command in fr3_joint1..7 order
    n_before = len(commands)
    good = StateFeeder(probe, Q_OFF, prefix='left_', order=reversed(range(7)))
    def law_commands():      # the armed law's (the stale zero after the feeder stops is not one of them)
        return [list(c.data) for c in commands[n_before:] if abs(c.data[1]) > 0.5]
    try:
        assert wait_for(lambda: len(law_commands()) > 20)
    finally:
        good.stop()
    for u in law_commands():
        assert u[1] < 0.0                                  # pushes joint 2 back to the reference
        assert [v for i, v in enumerate(u) if i != 1] == [0.0] * 6
    assert wait_for(lambda: int(diagnostics_values(diagnostics, 'sit_controller').get('invalid_missing_joints', 0))
                    >= 5)


def test_set_parameters_live_applies_in_range_values_only(ros_domain):
    _, start, probe = ros_domain
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    # the estimate off: on a state held still its integral grows the command whatever rho does
    start_controller(start, '-p', 'state_timeout_s:=2.0', '-p', 'disturbance_estimate.rate:=0.0')
    feeder = StateFeeder(probe, Q_OFF)
    try:
        assert wait_for(lambda: len(rows) > 30)            # past the 50 ms horizon
        shipped_rho = read_node_parameters(CONTROLLER_PARAMS)['gains.rho']
        assert rho_seen(rows[-1].data) == pytest.approx(shipped_rho)
        u_before = commands[-1].data[1]

        result, = probe.set_parameters('sit_controller', {'gains.rho': 4.0})   # (a larger rho puts a(t) on its bound)
        assert result.successful, result.reason
        n = len(rows)
        assert wait_for(lambda: len(rows) > n + 30)
        # the next tick: a row published before the set can still come after the reply (another topic), so
        # rows[n:] is a few of the shipped rho at most, then rho 4 for good
        seen = [rho_seen(row.data) for row in rows[n:]]
        first = next((i for i, rho in enumerate(seen) if rho == pytest.approx(4.0)), len(seen))
        assert first <= 10, seen
        assert all(rho == pytest.approx(shipped_rho) for rho in seen[:first]), seen
        assert all(rho == pytest.approx(4.0) for rho in seen[first:]), seen
        assert abs(commands[-1].data[1]) < 0.8 * abs(u_before)
        # outside the admissible set (the nominal damping beyond the sampled-data bound)
        result, = probe.set_parameters('sit_controller', {'gains.rho': 12.0})
        assert not result.successful and 'gains.rho' in result.reason and 'sampled-data' in result.reason

        # out of range, scalar (rclpy checks the FloatingPointRange) and array (our ConfigError)
        result, = probe.set_parameters('sit_controller', {'gains.rho': 1e9})
        assert not result.successful and '10000' in result.reason
        result, = probe.set_parameters('sit_controller', {'gains.K': [600.0] * 7})
        assert not result.successful
        assert 'gains.K' in result.reason and '[0.1, 500.0]' in result.reason
        # a batch with one bad value changes nothing
        # an atomic batch with one bad value (omega far below the current |zeta| at the shipped c_lo = 4 rho /
        # omega: a barrier too narrow to hold the rated disturbance) changes nothing
        shipped_omega = read_node_parameters(CONTROLLER_PARAMS)['gains.omega']
        result = probe.set_parameters_atomically('sit_controller', {'gains.rho': 0.01 * shipped_rho / shipped_omega,
                                                                    'gains.omega': 0.01})
        assert not result.successful and 'gains.omega' in result.reason and 'barrier' in result.reason
        # read-only
        result, = probe.set_parameters('sit_controller', {'limits.tau_max_nm': [10.0] * 7})
        assert not result.successful and 'read-only' in result.reason
        values = probe.get_parameters('sit_controller', ['gains.rho', 'gains.K', 'limits.tau_max_nm'])
        assert values['gains.rho'] == 4.0 and list(values['gains.K']) == [25.0] * 7
        assert values['limits.tau_max_nm'][0] == 87.0
        n = len(rows)
        assert wait_for(lambda: len(rows) > n + 5)
        assert rho_seen(rows[-1].data) == pytest.approx(4.0)
    finally:
        feeder.stop()


def test_stale_state_commands_zero_then_rearms(ros_domain):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    start_controller(start, '-p', 'diagnostics_period_s:=0.1')      # default state_timeout_s: 20 ms
    feeder = StateFeeder(probe, Q_OFF)
    assert wait_for(lambda: len(commands) > 20 and abs(commands[-1].data[1]) > 0.5, 60.0)   # a node starting
    feeder.stop()
    assert wait_for(lambda: list(commands[-1].data) == ZERO), 'no zero after the state went stale'
    assert wait_for(lambda: diagnostics_values(diagnostics, 'sit_controller').get('_level') == 2)
    status = diagnostics_values(diagnostics, 'sit_controller')
    assert status['armed'] == 'False' and int(status['stale_events']) >= 1
    # fresh states: re-armed automatically with fresh generators (t since arming restarts at 0)
    n = len(rows)
    feeder = StateFeeder(probe, Q_OFF)
    try:
        assert wait_for(lambda: len(rows) > n + 5)
        assert min(telemetry.unpack(row.data)['t_since_arming_s'] for row in rows[n:]) == 0.0
        assert wait_for(lambda: int(diagnostics_values(diagnostics, 'sit_controller')
                                    .get('rearms_after_stale', 0)) >= 1)
        # ~/rearm refuses while the last state is older than state_timeout_s: a feeder stalled by a loaded
        # machine for 20 ms makes that happen, so the call is repeated until a fresh state is there
        responses = []
        assert wait_for(lambda: responses.append(probe.call(Trigger, '/sit_controller/rearm', Trigger.Request()))
                        or responses[-1].success, 20.0, 0.1), [r.message for r in responses[-3:]]
    finally:
        feeder.stop()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_shutdown_publishes_zero(ros_domain, signum):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    controller = start_controller(start, '-p', 'state_timeout_s:=5.0')
    feeder = StateFeeder(probe, Q_OFF)
    try:
        assert wait_for(lambda: len(commands) > 20 and abs(commands[-1].data[1]) > 0.5)
        controller.signal(signum)
        assert controller.wait() == 0, controller.log()
    finally:
        feeder.stop()
    assert wait_for(lambda: list(commands[-1].data) == ZERO, 5.0), commands[-1].data
    log = controller.log()
    assert 'zero torque commanded' in log
    # no controller manager here: the zero is the stop, and the log says what that means for a payload
    assert "no controller manager answers at '/controller_manager/switch_controller'" in log, log
    assert 'a payload it does not know falls' in log


def test_shutdown_stops_the_robot_through_the_controller_manager(ros_domain):
    """SIGTERM to a controller commanding the bridge: zero, then the forwarder deactivated (the robot
    holds the arm, whatever payload it carries) before the process exits 0."""
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    start('sim_bridge.bridge_node', ['-p', 'mode:=realtime', '-p', 'diagnostics_period_s:=0.1'], 'bridge')
    controller = start_controller(start, '-p', 'diagnostics_period_s:=0.1')
    bridge_status = lambda: diagnostics_values(diagnostics, 'sim_bridge')
    assert wait_for(lambda: int(diagnostics_values(diagnostics, 'sit_controller').get('ticks', 0)) > 100
                    and bridge_status().get('controller_state') == 'active', 60.0), controller.log()
    controller.signal(signal.SIGTERM)
    assert controller.wait() == 0, controller.log()
    log = controller.log()
    assert 'zero torque commanded' in log and 'robot stopped at shutdown' in log, log
    assert log.index('zero torque commanded') < log.index("stopping the robot: deactivating 'effort_controller'")
    assert wait_for(lambda: list(commands[-1].data) == ZERO)    # acknowledged is not yet taken by the probe
    assert wait_for(lambda: bridge_status().get('controller_state') == 'inactive'), bridge_status()


def test_invalid_parameter_file_refuses_to_start(ros_domain, tmp_path):
    _, start, _ = ros_domain
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sit_controller:\n  ros__parameters:\n    gains:\n'
                   '      K: [25.0, 25.0, 600.0, 25.0, 25.0, 25.0, 25.0]\n')
    controller = start(MODULE, ['--params-file', str(bad)], 'bad_controller')
    assert controller.wait() == 2
    assert "parameter 'gains.K'" in controller.log() and '[0.1, 500.0]' in controller.log()
    scalar = tmp_path / 'scalar.yaml'
    scalar.write_text('sit_controller:\n  ros__parameters:\n    gains:\n      rho: -1.0\n')
    controller = start(MODULE, ['--params-file', str(scalar)], 'bad_scalar')
    assert controller.wait() == 2
    assert "parameter 'gains.rho' = -1.0" in controller.log()
