"""Faults with the real-time bridge: the bridge killed (the controller goes stale, commands zero,
reports it); the controller killed (the bridge stops like the robot, recovers through
/action_server/error_recovery); the controller restarted while the bridge runs (re-arms cleanly from the current
state: first command 0, then rate-limited, no torque jump). The controller runs on the wall clock,
like on the real robot (stamps are the robot's, staleness is judged on the node clock)."""
import itertools
import signal

import pytest
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray

from sit_controller.bag.reader import BagReader
from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC
from sit_controller.core.gain_bounds import rho_bounds
from sit_controller.core.input_bounds import INPUT_MARGIN_FRACTION, largest_input_nm
from sit_controller.core.parameters import coerced_parameters
from sit_controller.core.params_file import read_node_parameters
from sit_controller.ros.loop import telemetry

from ros_helpers import CONTROLLER_PARAMS, TELEMETRY, ZERO, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

# tolerant thresholds on a shared 2-core machine: a hiccup must not look like the fault under test
BRIDGE = ['-p', 'mode:=realtime', '-p', 'diagnostics_period_s:=0.1', '-p', 'on_command_loss:=reflex_stop',
          '-p', 'comms_loss_ticks:=500', '-p', 'friction_residual_fraction:=1.0']
# These tests are about the protocol between the nodes, not the closed loop's dynamics. The real-time
# closed loop on the stock executor path has been seen to drive the arm into its limits on this
# machine (docs/safety.md, "Not done"). So the bridge keeps the model's joint friction (friction_residual_fraction
# 1, where its default is the robot's 0) and the torque is kept below every joint's friction
# (0.2 Nm < 0.248 Nm): the arm does not move. The rate limit is 20 Nm/s, so that "rate-limited" is
# visible within 0.2 Nm (10 ticks of ramp). Limits that small admit only a narrow barrier (the input check:
# c_max G_i omega within 0.95 tau_max_i) and a small K inside the sliding-loop bound, which scales with the
# reversal time 2 tau_max / dtau_max (20 ms here): protocol_gains computes them. The controller holds a posture
# on joint 2 at 0.6 of its barrier (past T), so its command is non-zero and |zeta| stays inside the barrier: a
# posture the arm cannot reach would be a persistent breach, the fault arm_not_following.
TAU_MAX_NM, DTAU_MAX_NM_S, K_PROTOCOL, T_PROTOCOL_S = 0.2, 20.0, 2.0, 2.0
RATED_DISTURBANCE_NM = [0.01] * 7           # what a 0.2 Nm robot is rated to hold (the barrier must hold it)
DU_MAX_NM = DTAU_MAX_NM_S * 0.001            # the torque-rate limit per 1 ms tick


def protocol_gains() -> tuple[float, float, float]:
    """(omega, rho, joint 2's offset in rad) for the shipped file with 0.2 Nm / 20 Nm/s limits, K = 2 1/s, the
    estimate and the feed-forward off: rho at the middle of its range, omega at 80 % of the input check's bound
    at that rho / omega (the bound depends on omega only through it), the offset 0.3 omega: zeta = K offset =
    0.6 omega once the arm (which does not move) is past T, and within 0.6 + 1.875 0.3 / T = 0.88 omega before."""
    flat = {**read_node_parameters(CONTROLLER_PARAMS), 'limits.tau_max_nm': [TAU_MAX_NM] * 7,
            'limits.dtau_max_nm_s': [DTAU_MAX_NM_S] * 7, 'gains.K': [K_PROTOCOL] * 7,
            'disturbance_estimate.rate': 0.0, 'friction.coulomb_nm': ZERO,
            'disturbance_estimate.max_nm': RATED_DISTURBANCE_NM}
    p = coerced_parameters(flat)
    ratio = sum(rho_bounds(p)) / 2.0 / p['gains.omega']                       # rho / omega at mid-range
    p['gains.rho'] = ratio * p['gains.omega']
    barrier_per_omega = (largest_input_nm(p) / p['gains.omega']).max()     # c_max max_i G_i (no estimate, no f_c)
    omega = 0.8 * (1.0 - INPUT_MARGIN_FRACTION) * TAU_MAX_NM / barrier_per_omega
    return float(omega), float(ratio * omega), float(0.3 * omega)


OMEGA, RHO, OFFSET_RAD = protocol_gains()
HOLD = [0.0, -0.7853981633974483 + OFFSET_RAD, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
CONTROLLER = ['--params-file', str(CONTROLLER_PARAMS), '-p', 'state_timeout_s:=0.2', '-p', 'diagnostics_period_s:=0.1',
              '-p', 'reference.type:=hold', '-p', f'reference.start_rad:={HOLD}', '-p', f'tbg.T_s:=[{T_PROTOCOL_S}]',
              '-p', f'limits.tau_max_nm:={[TAU_MAX_NM] * 7}', '-p', f'limits.dtau_max_nm_s:={[DTAU_MAX_NM_S] * 7}',
              '-p', f'gains.K:={[K_PROTOCOL] * 7}', '-p', f'gains.omega:={OMEGA}', '-p', f'gains.rho:={RHO}',
              '-p', 'disturbance_estimate.rate:=0.0', '-p', f'friction.coulomb_nm:={ZERO}',
              '-p', f'disturbance_estimate.max_nm:={RATED_DISTURBANCE_NM}']


def bridge_status(diagnostics):
    return diagnostics_values(diagnostics, 'sim_bridge')


def controller_status(diagnostics):
    return diagnostics_values(diagnostics, 'sit_controller')


def recover_if_stopped(probe, diagnostics):
    """A start-up hiccup may already have stopped the robot: recover, as an operator would."""
    if bridge_status(diagnostics).get('comms_violation') == 'True':
        assert probe.error_recovery() == GoalStatus.STATUS_SUCCEEDED


def test_a_killed_bridge_leaves_the_controller_commanding_zero_reporting_stale_states(ros_domain):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    bridge = start('sim_bridge.bridge_node', BRIDGE, 'bridge')
    controller = start('sit_controller.ros.controller_node', CONTROLLER, 'controller')
    assert wait_for(lambda: len(commands) > 200 and any(abs(v) > 0.05 for v in commands[-1].data)), controller.log()
    assert 'SAFETY FAULT' not in controller.log()
    assert wait_for(lambda: controller_status(diagnostics).get('armed') == 'True')
    bridge.kill()                                                       # SIGKILL, mid-run
    assert wait_for(lambda: list(commands[-1].data) == ZERO), controller.log()
    assert wait_for(lambda: controller_status(diagnostics).get('_level') == 2)
    status = controller_status(diagnostics)
    assert status['armed'] == 'False' and int(status['stale_events']) >= 1
    assert 'stale' in status['_message'] and float(status['state_age_s']) > 0.2
    assert 'state stale' in controller.log()
    assert controller.proc.poll() is None                               # still up, waiting for states


def test_a_restarted_controller_rearms_without_a_jump_after_its_kill_stopped_the_robot(ros_domain, tmp_path):
    _, start, probe = ros_domain
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    bridge = start('sim_bridge.bridge_node', BRIDGE, 'bridge')
    first = start('sit_controller.ros.controller_node', CONTROLLER, 'controller_1')
    assert wait_for(lambda: len(rows) > 300), first.log()
    recover_if_stopped(probe, diagnostics)
    accepted = int(bridge_status(diagnostics).get('commands_accepted', 0))
    assert wait_for(lambda: int(bridge_status(diagnostics).get('commands_accepted', 0)) > accepted + 100)

    # --- the controller killed: the bridge detects missing commands and stops like the robot
    first.kill()
    assert wait_for(lambda: bridge_status(diagnostics).get('comms_violation') == 'True'), bridge.log()
    status = bridge_status(diagnostics)
    assert status['_level'] == 2 and status['_message'] == 'communication_constraints_violation'
    assert status['held_command_nm'] == str(ZERO)                      # zero torque while stopped
    assert wait_for(lambda: 'communication_constraints_violation' in bridge.log())   # logged after the verdict
    assert probe.error_recovery() == GoalStatus.STATUS_SUCCEEDED      # /action_server/error_recovery
    assert wait_for(lambda: bridge_status(diagnostics).get('comms_violation') == 'False')

    # --- a new controller while the bridge runs: arms from the current state, no torque jump. Its own
    # bag holds every tick from the first (a probe may discover the new publishers late).
    n_rows = len(rows)
    accepted = int(bridge_status(diagnostics)['commands_accepted'])
    bag = tmp_path / 'second'
    second = start('sit_controller.ros.controller_node',
                   CONTROLLER + ['-p', 'log.enabled:=true', '-p', f'log.path:={bag}'], 'controller_2')
    assert wait_for(lambda: len(rows) > n_rows + round(1300 * T_PROTOCOL_S)), second.log()   # past its T
    assert wait_for(lambda: int(bridge_status(diagnostics).get('commands_accepted', 0)) > accepted + 100)
    assert bridge_status(diagnostics).get('comms_violation') == 'False'
    second.signal(signal.SIGINT)
    assert second.wait(30) == 0, second.log()
    reader = BagReader(bag)
    ticks = [telemetry.unpack(msg.data) for _, msg in reader.decoded([TELEMETRY])]
    new = [list(msg.data) for _, msg in reader.decoded([COMMAND_TOPIC])]
    arming = ticks[0]
    assert arming['t_since_arming_s'] == 0.0                           # generators restarted (t = 0)
    assert all(v == 0.0 for v in arming['eps']) and arming['zeta_norm'] == 0.0   # from the current state
    assert all(v == 0.0 for v in new[0])                               # the first command is 0
    assert max(abs(v) for c in new for v in c) > 0.05 and 'SAFETY FAULT' not in second.log()   # controlling
    assert all(v == 0.0 for v in new[-1])                              # the shutdown zero (SIGINT)
    new = new[:-1]
    for previous, current in itertools.pairwise(new):                        # in between, rate-limited
        assert all(abs(a - b) <= DU_MAX_NM + 1e-9 for a, b in zip(previous, current, strict=True)), (previous, current)
