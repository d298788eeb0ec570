"""What ros2cli's param verbs see, through the parameter services as ros2cli calls them:
`ros2 param dump` of both nodes lists every parameter with its value and the dump is accepted back by
the same node with --params-file; the documented `ros2 param set` examples do as their comments say."""
import re
import shlex

import pytest
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.parameter import get_parameter_value

from ros_helpers import CONTROLLER_PARAMS, ROOT, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

NODES = {
    'sit_controller': ('sit_controller.ros.controller_node', ROOT / 'config' / 'controller_task_space.yaml'),
    'sim_bridge': ('sim_bridge.bridge_node', ROOT / 'config' / 'sim_bridge.yaml'),
}


def _leaves(section: dict, prefix: str = '') -> dict:
    out = {}
    for key, value in section.items():
        if isinstance(value, dict):
            out.update(_leaves(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def _has_node(probe, node_name: str) -> bool:
    return node_name in probe.node.get_node_names()


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_param_dump_of_every_parameter_is_accepted_back(ros_domain, tmp_path, node_name):
    _, start, probe = ros_domain
    module, params_file = NODES[node_name]
    first = start(module, ['--params-file', str(params_file)], f'{node_name}_first')
    assert wait_for(lambda: first.proc.poll() is not None or _has_node(probe, node_name)), first.log()
    dumped = probe.dump_parameters(node_name)
    names = probe.call(ListParameters, f'/{node_name}/list_parameters', ListParameters.Request()).result.names
    values = _leaves(yaml.safe_load(dumped)[f'/{node_name}']['ros__parameters'])
    assert sorted(values) == sorted(names)                   # one GetParameters answers every name
    assert all(value is not None for value in values.values())
    if node_name == 'sit_controller':
        # an empty array is a typed, readable value ('ros2 param get' answers it); empty = not set to the core
        value = probe.call(GetParameters, f'/{node_name}/get_parameters',
                           GetParameters.Request(names=['reference.joints.start_rad'])).values[0]
        assert value.type == ParameterType.PARAMETER_DOUBLE_ARRAY and list(value.double_array_value) == []
        document = yaml.safe_load(params_file.read_text())
        section = next(v for k, v in document.items() if k in ('/**', 'sit_controller', '/sit_controller'))
        assert values['gains.rho'] == section['ros__parameters']['gains']['rho']
    first.signal(2)
    assert first.wait() == 0
    assert wait_for(lambda: not _has_node(probe, node_name))

    dump_file = tmp_path / f'{node_name}_dump.yaml'
    dump_file.write_text(dumped)
    second = start(module, ['--params-file', str(dump_file)], f'{node_name}_second')
    assert wait_for(lambda: second.proc.poll() is not None or _has_node(probe, node_name)), second.log()
    assert second.proc.poll() is None, f'the dump was refused:\n{second.log()}'
    assert probe.dump_parameters(node_name) == dumped


SET_EXAMPLE = re.compile(r'^ros2 param set /sit_controller (.+?)\s*(?:#\s*(.*))?$')


def documented_param_sets() -> list[tuple[str, str, str]]:
    """(name, value as typed, comment) of every `ros2 param set /sit_controller ...` line of the
    shell blocks of the README and docs/ros.md, in the order printed."""
    found = []
    for doc in (ROOT / 'README.md', ROOT / 'docs' / 'ros.md'):
        for line in doc.read_text().splitlines():
            match = SET_EXAMPLE.match(line)
            if match:
                name, value = shlex.split(match.group(1))
                found.append((name, value, match.group(2) or ''))
    return found


def test_documented_param_set_examples_do_what_their_comments_say(ros_domain):
    _, start, probe = ros_domain
    examples = documented_param_sets()
    assert {'gains.rho', 'gains.K', 'limits.tau_max_nm'} <= {name for name, _, _ in examples}
    assert any('out of range' in comment for _, _, comment in examples)
    node = start('sit_controller.ros.controller_node', ['--params-file', str(CONTROLLER_PARAMS)], 'controller')
    assert wait_for(lambda: node.proc.poll() is not None or _has_node(probe, 'sit_controller')), node.log()
    for name, value, comment in examples:
        # `ros2 param set` types the value as rclpy.parameter.get_parameter_value does (YAML rules)
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=get_parameter_value(value))])
        result, = probe.call(SetParameters, '/sit_controller/set_parameters', request).results
        if 'refused' not in comment:
            assert result.successful, (name, value, result.reason)
            continue
        assert not result.successful, (name, value)
        if 'out of range' in comment:
            assert 'out of range' in result.reason and 'Min' in result.reason, result.reason
        if 'read-only' in comment:
            assert 'read-only' in result.reason, result.reason
