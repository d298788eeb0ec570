"""Live parameter changes (`ros2 param set`, any node on the domain): the safety-relevant ones
(use_sim_time, state_timeout_s, limits, topics) and every name outside the node's table are
refused on both nodes, nothing changes; a gain is still retuned live (the refusal is selective)."""
import pytest
from rcl_interfaces.srv import ListParameters

from ros_helpers import CONTROLLER_PARAMS

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

REFUSED_CONTROLLER = {'use_sim_time': True, 'state_timeout_s': 10.0, 'limits.tau_max_nm': [87.0] * 7,
                      'command_topic': '/elsewhere', 'state_topic': '/elsewhere', 'no_such_parameter': 1.0}
REFUSED_BRIDGE = {'use_sim_time': True, 'lockstep_timeout_s': 10.0, 'comms_loss_ticks': 100000,
                  'on_command_loss': 'hold', 'no_such_parameter': 1.0}


def test_safety_relevant_or_unknown_parameters_are_read_only_while_running(ros_domain):
    _, start, probe = ros_domain
    controller = start('sit_controller.ros.controller_node', ['--params-file', str(CONTROLLER_PARAMS)], 'controller')
    bridge = start('sim_bridge.bridge_node', ['-p', 'mode:=lockstep'], 'bridge')
    for node, refused in (('sit_controller', REFUSED_CONTROLLER), ('sim_bridge', REFUSED_BRIDGE)):
        probe.call(ListParameters, f'/{node}/list_parameters', ListParameters.Request())   # up and serving
        before = probe.get_parameters(node, [name for name in refused if name != 'no_such_parameter'])
        for name, value in refused.items():
            (result,) = probe.set_parameters(node, {name: value})
            assert not result.successful, (node, name)
            assert name in result.reason or 'read-only' in result.reason or 'undeclared' in result.reason, result
        assert probe.get_parameters(node, list(before)) == before, node
    (result,) = probe.set_parameters('sit_controller', {'gains.rho': 5.8})
    assert result.successful, result.reason
    assert probe.get_parameters('sit_controller', ['gains.rho']) == {'gains.rho': 5.8}
    assert controller.proc.poll() is None and bridge.proc.poll() is None
