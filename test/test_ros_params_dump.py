"""`ros2 param dump` of both nodes lists every parameter with its value, and the dump is accepted back
by the same node with --params-file (through the parameter services, as ros2cli calls them)."""
import pytest
import yaml
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import GetParameters, ListParameters  # noqa: E402
from ros_helpers import ROOT, ros_domain, wait_for  # noqa: F401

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
def test_param_dump_has_every_parameter_and_is_accepted_back(ros_domain, tmp_path, node_name):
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
        assert values['gains.rho'] == yaml.safe_load(params_file.read_text())['sit_controller'][
            'ros__parameters']['gains']['rho']
    first.signal(2)
    assert first.wait() == 0
    assert wait_for(lambda: not _has_node(probe, node_name))

    dump_file = tmp_path / f'{node_name}_dump.yaml'
    dump_file.write_text(dumped)
    second = start(module, ['--params-file', str(dump_file)], f'{node_name}_second')
    assert wait_for(lambda: second.proc.poll() is not None or _has_node(probe, node_name)), second.log()
    assert second.proc.poll() is None, f'the dump was refused:\n{second.log()}'
    assert probe.dump_parameters(node_name) == dumped
