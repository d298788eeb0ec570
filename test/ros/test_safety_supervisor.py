"""The supervisor's faults over ROS:

- an arm that does not follow: the controller stalled (SIGSTOP, SIGCONT once the bridge reports the
  stop) against the real-time bridge in reflex_stop mode (the bare libfranka link), which latches
  communication_constraints_violation and holds zero. The
  controller must not wind up against the stopped arm: a persistent breach latches
  `arm_not_following` (zero, ERROR, the robot stopped: the forwarder deactivated), the bridge's
  /action_server/error_recovery then leaves the arm at rest, and ~/rearm re-arms from zero torque and the
  present posture and activates the forwarder again;
- another publisher on the command topic: ERROR, zero, no arming while it lasts; the "armed on"
  log line names the remapped state topic.
"""
import math
import signal
from types import SimpleNamespace

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from sit_controller.models import Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD
from sit_controller.ros.decisions.state_input import stamp_s
from sit_controller.ros.loop import telemetry

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, TELEMETRY, ZERO, StateFeeder, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)
DU_MAX_NM = 1000.0 * 0.001          # the default torque-rate limit per tick


def status(diagnostics, name):
    return diagnostics_values(diagnostics, name)


def _stalled_until_faulted(ros_domain) -> SimpleNamespace:
    """The realtime bridge (reflex_stop) and the controller in closed loop on the shipped quintic (5 s to
    the goal: stalled while the reference moves); the controller stopped (SIGSTOP) until the bridge reports
    communication_constraints_violation, then resumed (SIGCONT) until it latches arm_not_following. Returns
    the nodes, the probe and the collected topics."""
    _, start, probe = ros_domain
    run = SimpleNamespace(probe=probe, rows=probe.collect(Float64MultiArray, TELEMETRY),
                          commands=probe.collect(Float64MultiArray, COMMAND_TOPIC),
                          states=probe.collect(JointState, STATE_TOPIC))
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    run.bridge = start('sim_bridge.bridge_node', ['-p', 'mode:=realtime', '-p', 'diagnostics_period_s:=0.1',
                                                  '-p', 'on_command_loss:=reflex_stop'], 'bridge')
    run.controller = start('sit_controller.ros.controller_node',
                           ['--params-file', str(CONTROLLER_PARAMS), '-p', 'diagnostics_period_s:=0.1',
                            # the bridge's services answer late on one loaded core (> the default 100 ms)
                            '-p', 'state_timeout_s:=0.2', '-p', 'switch_timeout_s:=10.0'], 'controller')
    run.controller_status = lambda: status(diagnostics, 'sit_controller')
    bridge_status = lambda: status(diagnostics, 'sim_bridge')
    # armed and stepped (its diagnostics count the ticks; its telemetry ends at a fault that may come first)
    assert wait_for(lambda: int(run.controller_status().get('ticks', 0)) > 0, 60.0), run.controller.log()
    # a loaded machine may already have stopped the robot at start-up (and the controller faulted
    # on it): recover both, as an operator would, until the closed loop runs
    def running() -> bool:
        return bridge_status().get('comms_violation') == 'False' and run.controller_status().get('armed') == 'True'

    for _ in range(5):
        if bridge_status().get('comms_violation') == 'True':
            probe.error_recovery()
        if run.controller_status().get('fault'):
            probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
        if wait_for(running, 5.0):
            break
    assert running(), run.controller.log()
    run.stops_before = int(run.controller_status().get('robot_stops', 0))    # a start-up fault stops it too
    run.controller.signal(signal.SIGSTOP)             # stalled until the bridge has stopped the robot for it
    stopped = wait_for(lambda: bridge_status().get('comms_violation') == 'True')
    run.controller.signal(signal.SIGCONT)
    assert stopped, run.bridge.log()
    assert wait_for(lambda: run.controller_status().get('fault') == 'arm_not_following', 30.0), run.controller.log()
    run.bridge_status = bridge_status
    return run


def _recovered(run: SimpleNamespace) -> tuple[np.ndarray, np.ndarray]:
    """/action_server/error_recovery after the fault; (q, dq) of the states of the next second or more."""
    n_states = len(run.states)
    assert run.probe.error_recovery() == GoalStatus.STATUS_SUCCEEDED
    assert wait_for(lambda: len(run.states) > n_states + 100)
    assert wait_for(lambda: stamp_s(run.states[-1].header.stamp) - stamp_s(run.states[n_states].header.stamp) >= 1.0,
                    60.0)                                     # a second of states, by their stamps
    return (np.array([s.position for s in run.states[n_states:]]),
            np.array([s.velocity for s in run.states[n_states:]]))


def test_stalled_controller_latches_arm_not_following_instead_of_winding_up(ros_domain):
    run = _stalled_until_faulted(ros_domain)
    values = run.controller_status()
    assert values['_level'] == 2 and 'zero torque until ~/rearm' in values['_message']
    assert 'SAFETY FAULT (arm_not_following)' in run.controller.log()
    assert wait_for(lambda: list(run.commands[-1].data) == ZERO)
    # and the robot stopped: the forwarder deactivated through the controller manager (the arm held)
    assert wait_for(lambda: run.bridge_status().get('controller_state') == 'inactive'
                    and int(run.controller_status().get('robot_stops', 0)) == run.stops_before + 1), \
        (run.bridge_status(), run.controller.log())
    # the fault's cause: ticks in breach, as the node counts them (how long a run must last before the
    # fault: test_supervisor, on scripted stamps)
    assert int(values['breach_ticks']) > 0 and int(values['breach_events']) > 0, values
    # shut down with the robot it stopped: left held, no second switch
    run.controller.signal(signal.SIGTERM)
    assert run.controller.wait() == 0, run.controller.log()
    log = run.controller.log()
    assert log.count("stopping the robot: deactivating 'effort_controller'") == run.stops_before + 1, log
    assert 'switch_controller deactivating' not in log and run.bridge_status().get('controller_state') == 'inactive'


def test_error_recovery_after_arm_not_following_leaves_the_arm_at_rest(ros_domain):
    run = _stalled_until_faulted(ros_domain)
    q, dq = _recovered(run)
    # zero torque held: the arm is not thrown by a wound-up law
    assert np.all(q >= Q_MIN_TIGHT_RAD) and np.all(q <= Q_MAX_TIGHT_RAD), q
    assert np.max(np.abs(dq)) < 0.05, np.max(np.abs(dq))
    assert all(list(c.data) == ZERO for c in run.commands[-20:])


def test_rearm_after_arm_not_following_starts_from_zero_torque_at_the_present_posture(ros_domain):
    run = _stalled_until_faulted(ros_domain)
    _recovered(run)
    # ~/rearm: arms on the held state, the next one steps. The reference starts at the present posture
    # (x_ref = q: the arm at rest), the command from zero (within the rate limit of each tick since)
    n_rows = len(run.rows)
    starts = int(run.controller_status().get('robot_starts', 0))
    response = run.probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
    assert response.success, response.message
    assert wait_for(lambda: len(run.rows) > n_rows), run.controller.log()
    first = telemetry.unpack(run.rows[n_rows].data)
    assert first['t_since_arming_s'] > 0.0                    # a tick after the arming
    assert np.max(np.abs(first['x_ref'] - first['q'])) < 1e-4, (first['x_ref'], first['q'])
    assert np.max(np.abs(first['u'])) <= DU_MAX_NM * (1 + first['t_since_arming_s'] / 0.001) + 1e-9
    # the robot the fault stopped is started again: the forwarder active, commanded by the law
    assert wait_for(lambda: run.bridge_status().get('controller_state') == 'active'
                    and int(run.controller_status().get('robot_starts', 0)) == starts + 1), \
        (run.bridge_status(), run.controller.log())


def test_another_commander_blocks_arming_on_a_remapped_state_topic_while_it_lasts(ros_domain):
    _, start, probe = ros_domain
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    intruder = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    controller = start('sit_controller.ros.controller_node',
                       ['--params-file', str(CONTROLLER_PARAMS), '-p', 'reference.type:=hold', '-p', 'tbg.T_s:=[0.05]',
                        '-p', 'state_timeout_s:=2.0', '-p', 'diagnostics_period_s:=0.1',
                        '-r', '/franka/joint_states:=/left/franka/joint_states'], 'controller')
    controller_status = lambda: status(diagnostics, 'sit_controller')
    # the check runs every 0.5 s on the graph as discovered: states once the controller has seen it
    # (a commander not yet discovered cannot be seen: docs/safety.md)
    assert wait_for(lambda: 'another publisher' in controller_status().get('_message', '')), controller.log()
    q = list(HOME_Q)
    q[1] += 0.005
    feeder = StateFeeder(probe, q, topic='/left/franka/joint_states')
    try:
        assert wait_for(lambda: len(commands) > 50), controller.log()
        values = controller_status()
        assert values['_level'] == 2 and values['armed'] == 'False'
        n = len(commands)
        assert wait_for(lambda: len(commands) > n + 50)
        assert all(list(c.data) == ZERO for c in commands) and not rows, \
            ([telemetry.unpack(r.data)['t_s'] for r in rows[:3]], controller.log())     # never armed
        response = probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
        assert not response.success and 'another publisher' in response.message
        probe.node.destroy_publisher(intruder)                            # gone: it arms
        assert wait_for(lambda: len(rows) > 20 and abs(commands[-1].data[1]) > 0.5), controller.log()
        assert wait_for(lambda: controller_status().get('_level') == 0)
    finally:
        feeder.stop()
    log = controller.log()
    assert "armed on the first valid state on '/left/franka/joint_states'" in log
    assert 'another publisher on the command topic (' in log and int(values['foreign_commander_events']) == 1
    assert math.isfinite(float(values['state_age_s']))
