"""The bridge node behaves like franka_ros2's effort forwarder + the robot: starts from zero, drops
NaN commands, rejects wrong sizes, holds the last command (in real-time mode by default for ever,
as the forwarder does; with on_command_loss reflex_stop it stops after 20 missed ticks until
the ErrorRecovery action, as bare libfranka does). Joint 1's axis is vertical, so its measured effort
is the applied torque (gravity compensation adds nothing there)."""
import itertools
import math
import signal
import time

import pytest
from action_msgs.msg import GoalStatus
from controller_manager_msgs.srv import ListControllers, SwitchController
from diagnostic_msgs.msg import DiagnosticArray
from franka_msgs.msg import FrankaRobotState
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import CLOCK_TOPIC, COMMAND_TOPIC, DIAGNOSTICS_TOPIC, ROBOT_STATE_TOPIC, STATE_TOPIC
from sit_controller.ros.decisions.state_input import stamp_s

from ros_helpers import ZERO, diagnostics_array, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sim_bridge.bridge_node'

TICK_S = 0.001                 # the bridge's step


def start_bridge(start, mode, *extra):
    return start(MODULE, ['-p', f'mode:={mode}', '-p', 'diagnostics_period_s:=0.1', *extra], 'bridge')


def command(values):
    return Float64MultiArray(data=[float(v) for v in values])


def status(diagnostics):
    return diagnostics_values(diagnostics, 'sim_bridge')


def matched_both_ways(pub, diagnostics) -> bool:
    """The probe's command writer matched the bridge's reader and the bridge's reader the writer:
    discovery is one-sided for a while, and a single command sent before the reader knows the
    writer is lost (volatile durability), so a test that sends one must wait for both."""
    return pub.get_subscription_count() >= 1 and int(status(diagnostics).get('command_publishers', 0)) >= 1


def test_lockstep_forwarder_zero_start_nan_dropped_last_held(ros_domain):
    _, start, probe = ros_domain
    states = probe.collect(JointState, STATE_TOPIC)
    clocks = probe.collect(Clock, CLOCK_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    bridge = start_bridge(start, 'lockstep', '-p', 'lockstep_timeout_s:=0.005', '-p', 'arm_prefix:=left_')
    # before the first command: the initial state, re-published, never stepped, zero torque
    assert wait_for(lambda: len(states) >= 3)
    assert {stamp_s(s.header.stamp) for s in states} == {0.0}
    assert states[0].name[0] == 'left_fr3_joint1' and states[0].effort[0] == pytest.approx(0.0, abs=1e-9)
    assert wait_for(lambda: matched_both_ways(pub, diagnostics))

    pub.publish(command([3.0] + [0.0] * 6))
    assert wait_for(lambda: stamp_s(states[-1].header.stamp) > 0.05), bridge.log()
    assert states[-1].effort[0] == pytest.approx(3.0, abs=1e-9)          # held after the timeouts
    assert wait_for(lambda: int(status(diagnostics).get('lockstep_misses', 0)) > 10)
    assert clocks[-1].clock.sec * 1e9 + clocks[-1].clock.nanosec > 0      # /clock runs with the stamps

    pub.publish(command([math.nan] + [0.0] * 6))
    assert wait_for(lambda: int(status(diagnostics).get('dropped_non_finite', 0)) == 1)
    t_now = stamp_s(states[-1].header.stamp)
    assert wait_for(lambda: stamp_s(states[-1].header.stamp) > t_now + 0.02)
    assert states[-1].effort[0] == pytest.approx(3.0, abs=1e-9)
    assert all(math.isfinite(v) for v in states[-1].effort)
    assert status(diagnostics)['commands_accepted'] == '1' and status(diagnostics)['controller_state'] == 'active'


def list_controllers(probe):
    listed, = probe.call(ListControllers, '/controller_manager/list_controllers', ListControllers.Request()).controller
    return listed


def switch_controller(probe, activate=(), deactivate=(), strictness=SwitchController.Request.STRICT):
    request = SwitchController.Request(activate_controllers=list(activate), deactivate_controllers=list(deactivate),
                                       strictness=strictness)
    return probe.call(SwitchController, '/controller_manager/switch_controller', request)


def test_a_wrong_size_command_stops_the_robot_until_reactivated_from_zero_torque(ros_domain):
    """As on Jazzy: a wrong-size command makes the forwarder's update() fail, controller_manager
    deactivates it, franka_hardware stops the robot and its joint controllers hold the arm (here
    against a 2 kg payload the gravity compensation does not know, which a floating arm drops);
    list_controllers says inactive; switch_controller activate resumes from zero torque, rate-limited."""
    _, start, probe = ros_domain
    states = probe.collect(JointState, STATE_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    bridge = start_bridge(start, 'lockstep', '-p', 'lockstep_timeout_s:=0.005', '-p', 'payload_mass_kg:=2.0')
    assert wait_for(lambda: matched_both_ways(pub, diagnostics))
    listed = list_controllers(probe)
    assert (listed.name, listed.state, listed.type) == ('effort_controller', 'active',
                                                        'effort_controllers/JointGroupEffortController')
    assert listed.claimed_interfaces == [f'fr3_joint{i}/effort' for i in range(1, 8)]
    pub.publish(command([3.0] + [0.0] * 6))
    assert wait_for(lambda: states and states[-1].effort[0] == pytest.approx(3.0, abs=1e-9)), bridge.log()

    pub.publish(command([1.0] * 3))
    assert wait_for(lambda: status(diagnostics).get('controller_state') == 'inactive'), bridge.log()
    assert 'command of size 3 rejected' in bridge.log()
    listed = list_controllers(probe)
    assert listed.state == 'inactive' and listed.claimed_interfaces == []
    pub.publish(command([4.0] + [0.0] * 6))                # discarded while inactive
    assert wait_for(lambda: int(status(diagnostics).get('rejected_while_inactive', 0)) == 1)
    assert wait_for(lambda: int(status(diagnostics).get('ticks_since_nonzero_command', 0)) >= 1000), bridge.log()
    held = status(diagnostics)
    assert float(held['drift_since_nonzero_command_rad']) < 0.02, held      # held, not dropped by the payload
    assert held['held_command_nm'] == str(ZERO)

    response = switch_controller(probe, deactivate=['no_such_controller'])     # STRICT: refused, nothing switched
    assert not response.ok and 'no_such_controller' in response.message
    assert switch_controller(probe, activate=['effort_controller']).ok
    assert list_controllers(probe).state == 'active'
    n = len(states)
    assert wait_for(lambda: len(states) > n + 5)
    assert states[-1].effort[0] == pytest.approx(0.0, abs=1e-9)          # torque from zero, the hold released
    n = len(states)             # states[n - 1]: torque still zero
    rate_limited_ticks = int(status(diagnostics)['rate_limited_ticks'])    # unchanged while the torque is zero
    pub.publish(command([5.0] + [0.0] * 6))
    assert wait_for(lambda: any(s.effort[0] == pytest.approx(5.0, abs=1e-9) for s in states[n:])), bridge.log()
    # rate-limited from zero, 1 Nm a tick (1000 Nm/s): four ticks limited by the bridge's count, and never
    # faster between the samples the probe took, judged by their stamps (a loaded probe can lose some)
    assert wait_for(lambda: int(status(diagnostics)['rate_limited_ticks']) - rate_limited_ticks == 4), \
        status(diagnostics)
    ramp = [(round(stamp_s(s.header.stamp) / TICK_S), s.effort[0]) for s in states[n - 1:]]
    ramp = ramp[:next(i for i, (_, effort) in enumerate(ramp) if effort == pytest.approx(5.0, abs=1e-9)) + 1]
    rates = [(e1 - e0) / (k1 - k0) for (k0, e0), (k1, e1) in itertools.pairwise(ramp)]
    assert ramp[0][1] == pytest.approx(0.0, abs=1e-9) and ramp[-1][0] - ramp[0][0] >= 5, ramp
    assert max(rates) <= 1.0 + 1e-9 and min(rates) >= 0.0, ramp


def test_realtime_default_holds_the_last_command_for_ever_like_the_forwarder(ros_domain):
    _, start, probe = ros_domain
    states = probe.collect(JointState, STATE_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    bridge = start_bridge(start, 'realtime')
    assert wait_for(lambda: matched_both_ways(pub, diagnostics) and len(states) > 5)
    pub.publish(command([2.0] + [0.0] * 6))    # then silence: the forwarder applies it for ever
    assert wait_for(lambda: int(status(diagnostics).get('held_nonzero_ticks', 0)) > 500), bridge.log()
    values = status(diagnostics)
    assert values['comms_violation'] == 'False' and values['on_command_loss'] == 'hold'
    assert int(values['held_nonzero_ticks_max']) >= int(values['held_nonzero_ticks'])
    assert wait_for(lambda: states[-1].effort[0] == pytest.approx(2.0, abs=1e-9)), states[-1].effort   # the probe lags
    pub.publish(command(ZERO))            # a zero ends the count: nothing non-zero is held
    assert wait_for(lambda: status(diagnostics).get('held_nonzero_ticks') == '0'), bridge.log()


def test_realtime_reflex_stop_after_20_missed_ticks_until_error_recovery(ros_domain):
    """Bare libfranka: the comms reflex (zero commanded, the arm held), robot_state REFLEX with the error
    flag, recovery through the ErrorRecovery action, then commands accepted again."""
    _, start, probe = ros_domain
    states = probe.collect(JointState, STATE_TOPIC)
    robot_states = probe.collect(FrankaRobotState, ROBOT_STATE_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    bridge = start_bridge(start, 'realtime', '-p', 'on_command_loss:=reflex_stop')
    assert wait_for(lambda: matched_both_ways(pub, diagnostics) and len(states) > 5)
    assert status(diagnostics).get('comms_violation') != 'True'     # no command yet: nothing to miss

    pub.publish(command([2.0] + [0.0] * 6))    # then silence: 20 ticks later the robot stops
    assert wait_for(lambda: status(diagnostics).get('comms_violation') == 'True'), bridge.log()
    assert status(diagnostics)['_level'] == 2
    assert status(diagnostics)['_message'] == 'communication_constraints_violation'
    assert wait_for(lambda: robot_states[-1].robot_mode == FrankaRobotState.ROBOT_MODE_REFLEX)
    assert robot_states[-1].current_errors.communication_constraints_violation
    assert not robot_states[-1].current_errors.joint_velocity_violation
    pub.publish(command([4.0] + [0.0] * 6))
    assert wait_for(lambda: int(status(diagnostics).get('rejected_while_stopped', 0)) >= 1)
    assert status(diagnostics)['held_command_nm'] == str(ZERO)     # zero commanded while stopped
    assert wait_for(lambda: abs(states[-1].velocity[0]) < 0.01)          # at rest (held: the velocity reflex test)

    assert probe.error_recovery() == GoalStatus.STATUS_SUCCEEDED      # /action_server/error_recovery
    assert wait_for(lambda: status(diagnostics).get('comms_violation') == 'False')
    assert wait_for(lambda: robot_states[-1].robot_mode == FrankaRobotState.ROBOT_MODE_MOVE)
    assert not robot_states[-1].current_errors.communication_constraints_violation
    assert robot_states[-1].last_motion_errors.communication_constraints_violation
    accepted = int(status(diagnostics)['commands_accepted'])
    q_before_rad = states[-1].position[0]
    pub.publish(command([5.0] + [0.0] * 6))    # acts for 20 ticks, then the second comms reflex
    assert wait_for(lambda: int(status(diagnostics).get('comms_violations', 0)) == 2), bridge.log()
    assert int(status(diagnostics)['commands_accepted']) == accepted + 1
    # The torque acted: 5 Nm on fr3_joint1 for 20 ticks turns it ~2 mrad, and the stop holds it there (a
    # position persists, where the 20 ms of raised effort can fall between what a loaded probe takes).
    assert wait_for(lambda: abs(states[-1].velocity[0]) < 0.01 and states[-1].position[0] - q_before_rad > 5e-4), \
        (states[-1].position[0] - q_before_rad, bridge.log())


def test_joint_velocity_reflex_when_a_raw_command_drives_joint_7_into_its_end(ros_domain):
    """12 Nm on fr3_joint7 from home: it breaks its speed limit on the way to its upper end; the robot
    stops (zero, commands refused) and holds the arm where it stopped instead of letting it coast,
    robot_state says so, the ErrorRecovery action clears it."""
    _, start, probe = ros_domain
    states = probe.collect(JointState, STATE_TOPIC)
    robot_states = probe.collect(FrankaRobotState, ROBOT_STATE_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    bridge = start_bridge(start, 'lockstep', '-p', 'lockstep_timeout_s:=0.002')
    assert wait_for(lambda: matched_both_ways(pub, diagnostics) and len(robot_states) > 0)
    assert robot_states[-1].robot_mode == FrankaRobotState.ROBOT_MODE_MOVE
    assert list(robot_states[-1].measured_joint_state.name) == list(states[-1].name)

    pub.publish(command([0.0] * 6 + [12.0]))
    assert wait_for(lambda: status(diagnostics).get('current_error') == 'joint_velocity_violation'), bridge.log()
    assert status(diagnostics)['_level'] == 2 and status(diagnostics)['velocity_violations'] == '1'
    assert 'joint_velocity_violation: fr3_joint7' in bridge.log()
    assert wait_for(lambda: robot_states[-1].robot_mode == FrankaRobotState.ROBOT_MODE_REFLEX)
    errors = robot_states[-1].current_errors
    assert errors.joint_velocity_violation and not errors.communication_constraints_violation
    pub.publish(command([0.0] * 6 + [-1.0]))
    assert wait_for(lambda: int(status(diagnostics).get('rejected_while_stopped', 0)) >= 1)
    assert status(diagnostics)['held_command_nm'] == str(ZERO)     # zero while stopped
    # it was moving fast: the bridge's own peak since the 12 Nm (the -1 was refused: no new command), not the
    # probe's samples, whose few fast ones a loaded probe can lose
    assert diagnostics_array(status(diagnostics), 'speed_max_since_nonzero_command_rad_s')[6] > 2.0
    assert wait_for(lambda: abs(states[-1].velocity[6]) < 0.01, 60.0), bridge.log()
    # held from the reflex on: stopped within joint 7's torque limit (from ~5 rad/s: < 0.1 rad of
    # overshoot), at rest 0.2 s later; coasting, it would still run towards its end, ~1 rad further
    reflex = next(r.measured_joint_state for r in robot_states if r.robot_mode == FrankaRobotState.ROBOT_MODE_REFLEX)
    t_reflex_s = stamp_s(reflex.header.stamp)
    assert wait_for(lambda: stamp_s(states[-1].header.stamp) > t_reflex_s + 0.3)
    after = [s for s in list(states) if stamp_s(s.header.stamp) > t_reflex_s + 0.2]
    assert max(abs(s.velocity[6]) for s in after) < 0.05
    assert max(abs(s.position[6] - reflex.position[6]) for s in after) < 0.1

    assert probe.error_recovery() == GoalStatus.STATUS_SUCCEEDED
    assert wait_for(lambda: robot_states[-1].robot_mode == FrankaRobotState.ROBOT_MODE_MOVE), bridge.log()
    assert robot_states[-1].last_motion_errors.joint_velocity_violation
    assert not robot_states[-1].current_errors.joint_velocity_violation
    assert 'left joint_velocity_violation' in bridge.log()


def test_loop_statistics_window_opens_after_counted_commands_not_wall_time(ros_domain):
    """A fast machine answers 600 states well within a second: the statistics must still cover the
    commands after the warm-up (a wall-clock warm-up left them empty and lockstep_rtf NaN)."""
    import numpy as np
    import rclpy
    from rclpy.context import Context

    from sim_bridge.bridge_node import BridgeNode
    from sim_bridge.loop_stats import STATS_WARMUP_COMMANDS
    from sit_controller.models import JOINT_NAMES
    domain_id, _, _ = ros_domain
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = BridgeNode(context=context)
        extra = 100
        for _ in range(STATS_WARMUP_COMMANDS + extra):
            node.publish_state()
            node.on_command(np.zeros(len(JOINT_NAMES)), time.monotonic_ns())
            node.step()
        stats = node.loop_statistics()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert stats['commands'] == extra + 1
    assert stats['window_s'] > 0.0 and stats['latency_us'] is not None
    assert stats['latency_us']['n'] == extra


def test_lockstep_says_so_when_the_controller_stops_answering(ros_domain):
    """The forwarder holds the last command, so a dead controller's bridge keeps stepping with it;
    it must not look healthy: WARN from the first unanswered state, ERROR and an error line once
    three pile up, an info line and OK again when commands resume."""
    _, start, probe = ros_domain
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    answering = [True]
    answered = []

    def answer(state):
        if answering[0]:
            pub.publish(command([1.0] + [0.0] * 6))
            answered.append(stamp_s(state.header.stamp))

    probe.node.create_subscription(JointState, STATE_TOPIC, answer, 10)
    bridge = start_bridge(start, 'lockstep', '-p', 'lockstep_timeout_s:=0.05')
    assert wait_for(lambda: len(answered) > 50), bridge.log()
    assert wait_for(lambda: status(diagnostics).get('_message') == 'running')
    answering[0] = False                                               # the controller dies
    assert wait_for(lambda: status(diagnostics).get('_level') == 2), bridge.log()
    assert 'no command for the last' in status(diagnostics)['_message']
    assert wait_for(lambda: 'no command answered the last 3 states' in bridge.log()), bridge.log()
    answering[0] = True                                                # a new controller answers
    n = len(answered)
    pub.publish(command([1.0] + [0.0] * 6))
    assert wait_for(lambda: len(answered) > n + 20 and status(diagnostics).get('_level') == 0), bridge.log()
    assert 'commands resumed after' in bridge.log()


def test_error_recovery_action_moves_with_the_arm_prefix_like_franka_hardware(ros_domain):
    """franka_action_server.cpp: node `action_server` in the namespace of the prefix without its '_'."""
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from sim_bridge.bridge_node import BridgeNode
    domain_id, _, _ = ros_domain
    names = {}
    for prefix in ('', 'left_'):
        context = Context()
        rclpy.init(context=context, domain_id=domain_id)
        try:
            node = BridgeNode(context=context, parameter_overrides=[Parameter('arm_prefix', value=prefix)])
            names[prefix] = node.recovery.action_name
            node.recovery.destroy()
            node.destroy_node()
        finally:
            rclpy.shutdown(context=context)
    assert names == {'': '/action_server/error_recovery', 'left_': '/left/action_server/error_recovery'}


def test_sigint_stops_the_robot_serving_switch_controller_while_a_commander_remains(ros_domain):
    """As controller_manager at its shutdown: the forwarder deactivated (the arm held); and a controller
    stopped by the same Ctrl-C (a launch's nodes all get it) still has its switch_controller answered."""
    _, start, probe = ros_domain
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(Float64MultiArray, COMMAND_TOPIC)      # a commander still there at the stop
    bridge = start_bridge(start, 'realtime')
    assert wait_for(lambda: matched_both_ways(pub, diagnostics) and status(diagnostics).get('controller_state')
                    == 'active'), bridge.log()
    client = probe.node.create_client(SwitchController, '/controller_manager/switch_controller')
    assert client.wait_for_service(timeout_sec=20.0)
    bridge.signal(signal.SIGINT)
    assert wait_for(lambda: 'stopping:' in bridge.log(), 20.0), bridge.log()
    request = SwitchController.Request(deactivate_controllers=['effort_controller'],
                                       strictness=SwitchController.Request.BEST_EFFORT)
    future = client.call_async(request)
    assert wait_for(future.done, 20.0), bridge.log()
    assert future.result().ok                                  # already inactive: nothing to switch, answered
    assert "stopping: 'effort_controller' deactivated, the robot holds the arm" in bridge.log()
    assert bridge.alive()                                      # serving while the commander is there
    probe.node.destroy_publisher(pub)                          # the commander gone: the bridge exits
    assert bridge.wait(30.0) == 0, bridge.log()
