"""sim_bridge.bridge_node in process: BridgeNode's own steps (a command to the forwarder, a plant step, the
run's end, its results) called directly on a node in a context of its own, no loop and no peer (the node
over a live graph: test_ros_bridge.py)."""
import json

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from sim_bridge.bridge_node import BridgeNode
from sim_bridge.forwarder import CommandVerdict, ControllerState
from sit_controller.models import JOINT_NAMES

from ros_helpers import next_domain_id

pytestmark = pytest.mark.ros          # an rclpy context in this process (make test-fast skips)

N = len(JOINT_NAMES)


@pytest.fixture
def bridge():
    """bridge(**parameters) -> a BridgeNode with these parameter overrides; destroyed, its context shut down."""
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    nodes = []

    def make(**parameters) -> BridgeNode:
        nodes.append(BridgeNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in parameters.items()]))
        return nodes[-1]

    try:
        yield make
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)


def test_an_accepted_command_is_the_next_steps_torque(bridge):
    node = bridge(command_delay_ticks=0)
    command_nm = np.full(N, 0.5)                          # inside one tick's 1 Nm rate limit
    assert node.on_command(command_nm, 0) is CommandVerdict.ACCEPTED
    node.step()
    np.testing.assert_array_equal(node.plant.last_applied_torque_nm, command_nm)


def test_a_wrong_size_command_deactivates_the_forwarder(bridge):
    node = bridge()
    assert node.on_command(np.ones(N - 1), 0) is CommandVerdict.REJECTED_WRONG_SIZE
    assert node.forwarder.state is ControllerState.INACTIVE


def test_an_unreadable_command_is_judged_as_the_wrong_size(bridge):
    assert bridge().on_command(None, 0) is CommandVerdict.REJECTED_WRONG_SIZE


def test_the_plant_holds_the_arm_while_the_forwarder_is_inactive(bridge):
    node = bridge(controller_active_at_start=False)
    node.step()
    assert node.plant.holding
    node.forwarder.activate()
    node.step()
    assert not node.plant.holding


def test_the_run_is_finished_after_duration_s_of_steps(bridge):
    node = bridge(duration_s=0.005)
    for _ in range(4):
        node.step()
    assert not node.finished
    node.step()
    assert node.finished


def test_the_results_path_gets_the_loop_statistics(bridge, tmp_path):
    node = bridge(results_path=str(tmp_path / 'bridge.json'), mode='lockstep')
    node.step()
    node.write_results()
    results = json.loads((tmp_path / 'bridge.json').read_text())
    assert results['mode'] == 'lockstep' and results['sim_time_s'] == pytest.approx(node.plant.time_s)
