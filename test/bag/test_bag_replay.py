"""Offline replay judges the recorded states as the node does (StateInput.check: rejected messages,
the safe set, the fault latch and its clearing by ~/rearm) and recomputes every tick exactly.

The bag is written in process with ControllerLog from a run that reacts to each verdict as the
node does (docs/safety.md): ignored states are not answered, a fault disarms and latches until
~/rearm, which re-arms on the state held. No ROS process or context (serialization only)."""
from pathlib import Path

import numpy as np
import pytest

from sit_controller.bag.controller_log import ControllerLog, parameters_file
from sit_controller.bag.replay import offline_replay
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.models import HOME_Q, JOINT_NAMES
from sit_controller.paths import config_dir
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.decisions.state_verdicts import Action
from sit_controller.ros.loop import telemetry

from ros_helpers import joint_state

CONTROLLER_PARAMS = config_dir() / 'controller_joint_space.yaml'


def write_run(bag: Path) -> tuple[dict, int]:
    """A 300-state run with rejected messages, a fault, states while latched and a ~/rearm; returns
    (the node-side judgement counts, ticks answered)."""
    parameters = parameters_file(CONTROLLER_PARAMS)
    controller = SitController(ControllerConfig.from_parameters(parameters))
    lim = controller.config.limits
    judge = StateInput(JOINT_NAMES, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s)
    clock = iter(range(1, 10**9))
    log = ControllerLog(bag, node_name='sit_controller', fully_qualified_name='/sit_controller',
                        state_topic=STATE_TOPIC, command_topic=COMMAND_TOPIC,
                        qos={}, clock_ns=lambda: next(clock) * 1000)
    log.parameters(parameters)
    counts, row, ticks = {}, np.zeros(telemetry.SIZE), 0
    unsafe = np.array(HOME_Q)
    unsafe[1] = lim.q_max_rad[1] + 0.05
    messages = []
    for k in range(300):
        q = np.array(HOME_Q) + 0.2 * np.sin(0.01 * k + np.arange(7))
        dq = 2.0 * np.cos(0.01 * k + np.arange(7))
        messages.append(joint_state(k * 1e-3, unsafe if k == 150 else q, dq))
        if k in (40, 160):
            messages.append(joint_state(k * 1e-3, q, dq))                   # repeated: not_newer
        if k == 70:
            messages.append(joint_state((k + 1) * 1e-3, q, dq, JOINT_NAMES[:6]))   # missing_joints
        if k == 100:
            messages.append(joint_state((k - 5) * 1e-3, q, dq))             # stamp_backwards
    for msg in messages:
        log.state(msg)
        verdict = judge.check(msg.name, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, msg.position,
                              msg.velocity)
        counts[verdict.counter] = counts.get(verdict.counter, 0) + 1
        if verdict.action == Action.IGNORE:
            continue
        if verdict.action != Action.STEP:                         # FAULT / ZERO: zero torque, disarmed
            controller.disarm()
            if judge.t_s >= 0.2 and judge.clear_fault() is None:      # ~/rearm once the arm is safe again
                counts['faults_cleared'] = counts.get('faults_cleared', 0) + 1
                controller.arm(judge.t_s, judge.q, judge.dq, from_present=True)   # as the node re-arms
            continue
        if not controller.armed:
            controller.arm(judge.t_s, judge.q, judge.dq)
        u = controller.step(judge.t_s, judge.q, judge.dq)
        log.command(u)
        log.telemetry(telemetry.pack(controller, judge.t_s, judge.q, judge.dq, row))
        ticks += 1
    log.close()
    return counts, ticks


@pytest.fixture(scope='module')
def replayed(tmp_path_factory):
    """(the run's counts, its ticks, offline_replay's result) of write_run's bag."""
    path = tmp_path_factory.mktemp('offline')
    counts, ticks = write_run(path / 'run')
    assert counts['invalid_position_outside_limits'] == 1 and counts['states_while_faulted'] > 1   # the case
    assert counts['faults_cleared'] == 1 and ticks > 200
    return counts, ticks, offline_replay(path / 'run', path / 'replay')


def test_offline_replay_judges_the_states_as_the_node_did(replayed):
    counts, _, result = replayed
    assert result['states_judged'] == counts
    assert result['arming_ticks'] == 2                       # the first state and the ~/rearm


def test_offline_replay_recomputes_every_command_exactly(replayed):
    _, ticks, result = replayed
    assert result['ticks_compared'] == ticks and result['max_abs_diff_nm'] == 0.0
