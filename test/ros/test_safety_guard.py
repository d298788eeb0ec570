"""A dead or stalled controller on the real stack: the forwarder applies its last torque for ever.
With command_guard running, SIGKILL or SIGSTOP of the controller makes the guard stop the robot
through the controller manager (switch_controller deactivates the forwarder; the bridge, like
franka_hardware, then stops the robot, whose joint controllers hold the arm). Controller on paper
case a (config/controller_joint_space.yaml), a payload of 0, 2 or 3 kg the gravity compensation does
not know, killed at rest (after the motion) or mid-transient: over the next 2 s of sim time the
arm drifts less than 0.02 rad, stays inside the position limits and below dq_max. The forwarder is
spawned inactive (the robot stopped, holding the arm) and started by the controller's ~/rearm once the
controller, the guard and the bridge see each other, as on the robot with `spawner --inactive`: a robot
floating at zero torque with a payload it does not know falls while discovery and arming take their time. All of it is
what the bridge counts over its sim-time ticks since the controller's last command
(drift_since_nonzero_command_rad, q_min/q_max_since_nonzero_command_rad,
speed_max_since_nonzero_command_rad_s over ticks_since_nonzero_command >= 2000), not samples of the
1 kHz state topic, which a loaded test process drops."""
import os
import signal

import numpy as np
import pytest
from controller_manager_msgs.srv import ListControllers, SwitchController
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC
from sit_controller.models import DQ_MAX_RAD_S, Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD
from sit_controller.ros.loop import telemetry
from sit_controller.ros.loop.threads import ROBOT_PC_FIFO_PRIORITY, realtime_launch_prefix

from ros_helpers import CONTROLLER_PARAMS, TELEMETRY, ZERO, diagnostics_array, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

BRIDGE = ['-p', 'mode:=realtime', '-p', 'diagnostics_period_s:=0.1',          # on_command_loss: hold (default)
          '-p', 'controller_active_at_start:=false']
CONTROLLER = ['--params-file', str(CONTROLLER_PARAMS), '-p', 'state_timeout_s:=0.2',    # case a: a 5 s quintic
              '-p', 'diagnostics_period_s:=0.1', '-p', 'switch_timeout_s:=10.0']
# the stop latches (the forwarder stays inactive): a controller stalled past the guard's timeout by this shared
# test machine's load (10 ms stalls happen here, under SCHED_FIFO too) would be stopped before the kill; and
# the bridge's services (a SCHED_OTHER thread, as controller_manager's) answer the switch later than on an idle
# machine: on one loaded core more than 2 s later (meanwhile the forwarder holds the last command)
GUARD = ['-p', 'diagnostics_period_s:=0.1', '-p', 'command_timeout_s:=0.05', '-p', 'switch_timeout_s:=10.0']
KILL_AT_S = {'at_rest': 5.5, 'mid_transient': 2.5}      # time since arming: after the motion / near peak speed


def robot_pc_prefix(priority: int) -> list[str]:
    """The robot PC's SCHED_FIFO priority (where this user may), given two CPUs at least: on one, the three
    FIFO nodes took it all (bridge 50 %, controller 22 %, guard 15 % of the core, their own SCHED_OTHER
    service and diagnostics threads and this test starved: `taskset -c 0`), which no robot PC does."""
    return realtime_launch_prefix(priority)[0] if len(os.sched_getaffinity(0)) > 1 else []


def _faulted_since_rearm(log_since_mark: str) -> bool:
    """A fault latched after this attempt's ~/rearm: in the log since the attempt's mark, once the start's
    answer is there, after the last 'cleared by ~/rearm' line. A fault latched between the mark and the
    rearm (the held arm's arm_not_following, late) is one that rearm cleared, not this attempt's."""
    if not any(answer in log_since_mark for answer in ('robot started', 'switch_controller activating')):
        return False
    return 'SAFETY FAULT' in log_since_mark[log_since_mark.rfind('cleared by ~/rearm') + 1:]


def _runs_to(controller, rows: list, armed_s: float, log_mark: int) -> bool:
    """The controller's telemetry reaches armed_s since its arming (True), or it latches a fault after the
    attempt's ~/rearm first (its log after log_mark)."""
    since_arming_s = lambda: telemetry.unpack(rows[-1].data)['t_since_arming_s'] if rows else 0.0
    faulted = lambda: _faulted_since_rearm(controller.log()[log_mark:])
    assert wait_for(lambda: since_arming_s() > armed_s or faulted(), 120.0), (since_arming_s(), controller.log())
    return not faulted()


@pytest.mark.parametrize(('fault', 'payload_kg', 'moment'),
                         [(signal.SIGKILL, kg, moment) for kg in (0.0, 2.0, 3.0) for moment in KILL_AT_S]
                         + [(signal.SIGSTOP, 2.0, 'at_rest')],
                         ids=lambda v: v.name if isinstance(v, signal.Signals) else str(v))
def test_the_command_guard_stops_the_robot_holding_the_arm(ros_domain, fault, payload_kg, moment):
    _, start, probe = ros_domain
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    # as on the robot PC: the watchdog above the controller (SCHED_FIFO where this user may)
    guard = start('sit_controller.ros.command_guard', GUARD, 'guard',
                  robot_pc_prefix(ROBOT_PC_FIFO_PRIORITY + 1))
    bridge_status = lambda: diagnostics_values(diagnostics, 'sim_bridge')
    guard_status = lambda: diagnostics_values(diagnostics, 'command_guard')
    forwarder = lambda: bridge_status()['controller_state']
    # the robot first, stopped (the forwarder inactive: the arm held whatever the payload), and the guard sees
    # its controller manager (on a loaded machine discovery takes its time)
    start('sim_bridge.bridge_node', BRIDGE + ['-p', f'payload_mass_kg:={payload_kg}'], 'bridge',
          robot_pc_prefix(ROBOT_PC_FIFO_PRIORITY))
    assert wait_for(lambda: guard_status().get('controller_manager_ready') == 'True' and bridge_status(), 60.0), \
        (guard_status(), guard.log())
    # the robot PC's priorities (where this user may): on a loaded test machine a starved controller misses
    # its ticks for longer than the guard's timeout, and the guard rightly stops the robot before the kill
    controller = start('sit_controller.ros.controller_node', CONTROLLER, 'controller',
                       robot_pc_prefix(ROBOT_PC_FIFO_PRIORITY))
    # the controller has armed and stepped (its diagnostics count the ticks: its telemetry ends at the
    # arm_not_following it may latch on the held arm before this probe matched it), and its writer matched the
    # bridge's and the guard's readers
    assert wait_for(lambda: int(diagnostics_values(diagnostics, 'sit_controller').get('ticks', 0)) > 0
                    and int(bridge_status().get('command_publishers', 0)) >= 2
                    and int(guard_status().get('publishers', 0)) >= 2, 60.0), \
        (guard_status(), bridge_status(), controller.log())
    assert bridge_status()['controller_state'] == 'inactive'      # held so far: nothing fell
    # while the arm was held its reference moved on, and within a second the controller latches
    # arm_not_following (rightly: the arm does not follow). ~/rearm clears that and starts the robot: the
    # forwarder activated, and the law armed on the held posture when the controller manager answers (torque
    # control and the law start together). The start of a controller on a stopped robot with a payload it
    # does not know (docs/ros.md). A loaded machine can starve the loop into arm_not_following before the
    # kill: the controller then stops the robot (held, whatever the payload), and ~/rearm starts it again, as
    # an operator would; at most four times (one loaded core starved it three times in a row, with 3 kg)
    for attempt in range(5):
        log_mark = len(controller.log())
        rows.clear()                                              # t_since_arming_s counts from the arming
        # refused while the fault's stop is unanswered (a slow controller manager): asked again, as an operator would
        assert wait_for(lambda: probe.call(Trigger, '/sit_controller/rearm', Trigger.Request()).success, 30.0, 0.2), \
            controller.log()
        assert wait_for(lambda: forwarder() == 'active', 30.0), (bridge_status(), controller.log())
        if _runs_to(controller, rows, KILL_AT_S[moment], log_mark):
            break
        assert attempt < 4, controller.log()
        assert wait_for(lambda: forwarder() == 'inactive', 30.0), (bridge_status(), controller.log())
    # the guard watches the controller it will lose
    assert guard_status()['watching'] == 'True', (guard_status(), guard.log(), controller.log())

    controller.signal(fault)
    # 2 s of sim time (2000 bridge ticks) since the controller's last command, and the robot stopped
    assert wait_for(lambda: int(bridge_status().get('ticks_since_nonzero_command', 0)) >= 2000
                    and int(guard_status().get('controller_stops', 0)) >= 1, 60.0), \
        (bridge_status(), guard_status(), guard.log())
    status = bridge_status()
    assert status['controller_state'] == 'inactive' and status['held_command_nm'] == str(ZERO), status
    assert guard_status()['zeros_commanded'] == '0' and 'robot stopped' in guard.log(), guard.log()
    listed, = probe.call(ListControllers, '/controller_manager/list_controllers', ListControllers.Request()).controller
    assert (listed.name, listed.state, listed.claimed_interfaces) == ('effort_controller', 'inactive', [])
    # every tick since the controller's last command (>= 2 s of sim time): drift, limits, speed
    assert float(status['drift_since_nonzero_command_rad']) < 0.02, status
    assert np.all(diagnostics_array(status, 'q_min_since_nonzero_command_rad') > Q_MIN_TIGHT_RAD), status
    assert np.all(diagnostics_array(status, 'q_max_since_nonzero_command_rad') < Q_MAX_TIGHT_RAD), status
    assert np.all(diagnostics_array(status, 'speed_max_since_nonzero_command_rad_s') < DQ_MAX_RAD_S), status
    assert guard.proc.poll() is None


def test_a_robot_already_stopped_is_the_guards_stop_not_a_zero(ros_domain):
    """Commands stop while the forwarder is already inactive (another node stopped the robot, which holds
    the arm): the controller manager answers the guard's stop ok, with nothing to switch, and the guard
    commands no zero (STRICT refused it: the guard reported a failed stop, 'a payload falls', and fell back
    to zeros the inactive forwarder discards). Against the bridge."""
    _, start, probe = ros_domain
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    guard = start('sit_controller.ros.command_guard', GUARD, 'guard')
    start('sim_bridge.bridge_node', BRIDGE, 'bridge')
    guard_status = lambda: diagnostics_values(diagnostics, 'command_guard')
    assert wait_for(lambda: guard_status().get('controller_manager_ready') == 'True', 60.0), guard.log()
    commands = probe.publisher(Float64MultiArray, COMMAND_TOPIC)
    # the guard's and the forwarder's readers matched the probe's writer, and the guard sees it
    assert wait_for(lambda: commands.get_subscription_count() >= 2 and guard_status().get('publishers') == '2',
                    60.0), guard_status()
    commands.publish(Float64MultiArray(data=[0.5] * 7))       # discarded by the inactive forwarder, seen by the guard
    assert wait_for(lambda: 'robot stopped' in guard.log(), 30.0), guard.log()
    assert wait_for(lambda: guard_status().get('controller_stops') == '1', 30.0), guard_status()
    assert guard_status()['zeros_commanded'] == '0' and 'already so' in guard.log(), guard.log()
    listed, = probe.call(ListControllers, '/controller_manager/list_controllers', ListControllers.Request()).controller
    assert listed.state == 'inactive'


def test_guard_warns_while_no_forwarder_is_matched(ros_domain):
    """A guard whose zero would reach nobody (no subscriber of the command topic but its own) says so."""
    _, start, probe = ros_domain
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    guard = start('sit_controller.ros.command_guard', ['-p', 'diagnostics_period_s:=0.1'], 'guard')
    guard_status = lambda: diagnostics_values(diagnostics, 'command_guard')
    assert wait_for(lambda: guard_status().get('forwarders_matched') == '0'), guard.log()
    assert guard_status()['_level'] == 1 and 'reach no forwarder' in guard_status()['_message']
    probe.collect(Float64MultiArray, COMMAND_TOPIC)     # a subscriber: a forwarder
    assert wait_for(lambda: guard_status().get('forwarders_matched') == '1'), guard_status()
    # no controller manager: the stop would be a zero, and the guard says so
    assert wait_for(lambda: 'no controller manager answers' in guard_status().get('_message', '')), guard_status()
    assert guard_status()['_level'] == 1 and guard_status()['stop'] == 'zero command'
    probe.node.create_service(SwitchController, '/controller_manager/switch_controller', lambda req, res: res)
    assert wait_for(lambda: guard_status().get('_level') == 0), guard_status()
    assert guard_status()['stop'] == 'switch_controller'


