"""Bad configuration: the controller node started with each bad parameter file refuses to start
(exit code 2) with a line naming the key, the value and what is allowed, and commands nothing.
All the nodes are started at once (each exits during start-up), while valid states are offered:
a node that wrongly started would arm and command."""
import re

import pytest
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import COMMAND_TOPIC
from sit_controller.core.params_file import read_node_parameters
from sit_controller.models import Q_MAX_TIGHT_RAD

from ros_helpers import HOME_Q, ROOT, StateFeeder

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sit_controller.ros.controller_node'
Q_MAX = [float(v) for v in Q_MAX_TIGHT_RAD]


def params(body: str) -> str:
    return 'sit_controller:\n  ros__parameters:\n' + body


CASES = {   # name -> (parameter file text, fragments the refusal line must contain)
    'malformed_yaml': (params('    gains: {rho: [1.0, 2.0\n    omega: 0.5\n'),
                       ['malformed_yaml.yaml', 'valid YAML']),
    'typo_core_key': (params('    gains:\n      rhoo: 2.0\n'),
                      ["parameter 'gains.rhoo' = 2.0", "did you mean 'gains.rho'"]),
    'typo_node_key': (params('    state_timout_s: 0.1\n'),
                      ["parameter 'state_timout_s' = 0.1", "did you mean 'state_timeout_s'"]),
    'wrong_type_string': (params("    gains:\n      rho: 'big'\n"), ["parameter 'gains.rho' = 'big'", 'double']),
    'wrong_type_integer': (params('    gains:\n      rho: 6\n'), ["parameter 'gains.rho' = 6", 'double']),
    'wrong_length': (params('    gains:\n      K: [25.0, 25.0, 25.0]\n'),
                     ["parameter 'gains.K'", 'of length 7']),
    'omega_zero': (params('    gains:\n      omega: 0.0\n'),
                   ["parameter 'gains.omega' = 0.0", '[0.0001, 1000.0]']),
    'omega_negative': (params('    gains:\n      omega: -0.5\n'), ["parameter 'gains.omega' = -0.5", '[0.0001']),
    'T_zero': (params('    tbg:\n      T_s: [0.0]\n'), ["parameter 'tbg.T_s'", '[0.01, 3600.0]']),
    'T_negative': (params('    tbg:\n      T_s: [-4.0]\n'), ["parameter 'tbg.T_s'", '-4.0', '[0.01, 3600.0]']),
    'q_min_not_below_q_max': (params(f'    limits:\n      q_min_rad: {Q_MAX}\n'),
                              [f"parameter 'limits.q_min_rad[0]' = {Q_MAX[0]}", 'below limits.q_max_rad[0]']),
    'reference_outside_limits': (params('    reference:\n      goal_rad: [0.0, -0.8, 0.0, 0.5, 0.0, 1.6, 0.8]\n'),
                                 ["parameter 'reference.goal_rad[3]' = 0.5", '[-3.0121, -0.1818]',
                                  'constraints.reference_margin_rad']),
    'state_timeout_out_of_range': (params('    state_timeout_s: 0.0\n'),
                                   ["parameter 'state_timeout_s' = 0.0", '[0.001, 10.0]']),
    # files that say nothing for this node: rclpy would start it on its defaults without a word
    'node_name_typo': ('sit_controler:\n  ros__parameters:\n    gains:\n      rho: 2.0\n',
                       ["node_name_typo.yaml has the sections ['sit_controler']", "'sit_controller'", "'/**'"]),
    'empty_file': ('', ['empty_file.yaml has an empty file', "a section for node '/sit_controller'"]),
    'scalar_only': ('just a string\n', ['scalar_only.yaml has a str, not a mapping']),
    'binary_file': (bytes(range(256)) * 4, ['binary_file.yaml: expected a YAML text file (byte 128 is not UTF-8)']),
    'over_1_mib': (params('    gains:\n      rho: 2.0\n') + ('#' * 99 + '\n') * 20_000,
                   ['over_1_mib.yaml has 2000061 bytes: expected at most 1048576 bytes']),
}


def test_each_bad_parameter_file_is_refused_naming_what_is_allowed(ros_domain, tmp_path):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    feeder = StateFeeder(probe, HOME_Q, rate_hz=100.0)
    try:
        nodes = {}
        for name, (text, _) in CASES.items():
            path = tmp_path / f'{name}.yaml'
            path.write_bytes(text if isinstance(text, bytes) else text.encode())
            nodes[name] = start(MODULE, ['--params-file', str(path)], name)
        codes = {name: node.wait(60.0) for name, node in nodes.items()}
    finally:
        feeder.stop()
    failures = []
    for name, (_, fragments) in CASES.items():
        log = nodes[name].log()
        refusal = [line for line in log.splitlines() if 'refusing to start' in line]
        if codes[name] != 2 or not refusal or not all(f in refusal[0] for f in fragments):
            failures.append((name, codes[name], log[-600:]))
        if 'Traceback' in log:
            failures.append((name, 'traceback', log[-600:]))
    assert not failures, failures
    assert commands == []                       # nothing was commanded, not even a zero
    assert re.search(r'parameter file \S*malformed_yaml.yaml:\d+:\d+: expected valid YAML',
                     nodes['malformed_yaml'].log())          # the file, line and column


@pytest.mark.parametrize('args, fragment', [
    (['--params-file', '/nonexistent/controller.yaml'], 'parameter file /nonexistent/controller.yaml'),
    (['-p', 'gains.rho:=-1.0'], "parameter 'gains.rho' = -1.0"),
], ids=['missing_file', 'bad_override'])
def test_a_missing_file_or_bad_command_line_override_is_refused(ros_domain, args, fragment):
    _, start, _ = ros_domain
    node = start(MODULE, args, 'controller')
    assert node.wait(60.0) == 2
    assert fragment in node.log() and 'refusing to start' in node.log()


def test_bridge_refuses_a_malformed_parameter_file_naming_its_position(ros_domain, tmp_path):
    """The bridge shares the controller's main() (node_main.run_node): the same clear refusal, exit code 2."""
    _, start, _ = ros_domain
    path = tmp_path / 'bridge.yaml'
    path.write_text('sim_bridge:\n  ros__parameters:\n    mode: [realtime\n')
    node = start('sim_bridge.bridge_node', ['--params-file', str(path)], 'bridge')
    assert node.wait(60.0) == 2
    assert re.search(r'refusing to start: cannot read the parameter file \S*bridge.yaml:\d+:\d+: expected valid YAML',
                     node.log())


def test_bridge_refuses_an_unknown_parameter_naming_the_closest(ros_domain):
    _, start, _ = ros_domain
    node = start('sim_bridge.bridge_node', ['-p', 'mdoe:=realtime'], 'bridge')
    assert node.wait(60.0) == 2
    assert "refusing to start: parameter 'mdoe' = 'realtime'" in node.log() and "did you mean 'mode'?" in node.log()


def test_under_a_namespace_only_wildcard_keyed_files_apply(ros_domain, tmp_path):
    """config/*.yaml are keyed '/**': under -r __ns:=/left their values are the node's (rclpy matches a
    'sit_controller:' key only to /sit_controller and would start /left/sit_controller on its defaults)."""
    _, start, probe = ros_domain
    left = ['-r', '__ns:=/left']
    controller = start(MODULE, ['--params-file', str(ROOT / 'config' / 'controller_joint_space.yaml'), *left],
                       'controller')
    bridge = start('sim_bridge.bridge_node', ['--params-file', str(ROOT / 'config' / 'sim_bridge.yaml'), *left,
                                              '-p', 'state_topic:=/left/states', '-p', 'command_topic:=/left/efforts'],
                   'bridge')
    node_keyed = tmp_path / 'node_keyed.yaml'
    node_keyed.write_text(params('    gains:\n      rho: 2.0\n'))
    refused = start(MODULE, ['--params-file', str(node_keyed), *left], 'refused')
    shipped = read_node_parameters(ROOT / 'config' / 'controller_joint_space.yaml')
    assert probe.get_parameters('left/sit_controller', ['gains.rho', 'gains.omega']) == {
        name: shipped[name] for name in ('gains.rho', 'gains.omega')}
    assert probe.get_parameters('left/sim_bridge', ['mode']) == {'mode': 'realtime'}
    assert refused.wait(60.0) == 2
    assert "has the sections ['sit_controller']: expected a section for node '/left/sit_controller' (a top-level " \
           "key 'sit_controller', '/left/sit_controller', '/**' or another rcl pattern matching it)" in refused.log()
    assert controller.proc.poll() is None and bridge.proc.poll() is None
