"""ros.parameters.arguments and ros.parameters.live without a node: the remaps rcl applies to a node's
name, the parameter-file refusals (each names the file), the live-change refusals (each names the field)."""
import pytest

from sit_controller.core.param_spec import ConfigError
from sit_controller.ros.parameters import arguments, live
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS

NODE = 'sit_controller'


@pytest.mark.parametrize(('argv', 'expected'), [
    (['prog'], '/sit_controller'),
    (['prog', '--ros-args', '-r', '__ns:=/left'], '/left/sit_controller'),
    (['prog', '--ros-args', '-r', '__ns:=left', '-r', '__node:=ctl'], '/left/ctl'),
    (['prog', '--ros-args', '-r', 'other_node:__ns:=/right'], '/sit_controller'),       # another node's rule
    (['prog', '--ros-args', '-r', 'sit_controller:__ns:=/right'], '/right/sit_controller'),
    (['prog', '-r', '__ns:=/outside', '--ros-args', '--', '-r', '__ns:=/after'], '/sit_controller'),  # not ROS args
])
def test_the_fully_qualified_name_follows_the_remaps_rcl_applies_to_this_node(argv, expected):
    assert arguments.node_fully_qualified_name(argv, NODE) == expected


def write(tmp_path, text: str) -> str:
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(('key', 'fully_qualified_name'), [
    ('sit_controller', '/sit_controller'), ('/sit_controller', '/sit_controller'), ('/**', '/left/sit_controller'),
    ('/left/sit_controller', '/left/sit_controller'), ('/**/sit_controller', '/left/sit_controller'),
    ('/*/sit_controller', '/left/sit_controller'),
])
def test_a_file_with_a_section_for_the_node_is_taken(tmp_path, key, fully_qualified_name):
    path = write(tmp_path, f'{key}:\n  ros__parameters:\n    gains.rho: 8.0\n')
    arguments.check_parameter_file(path, fully_qualified_name)


@pytest.mark.parametrize(('text', 'found'), [
    ('', 'an empty file'),
    ('3\n', 'a int, not a mapping'),
    ('sim_bridge:\n  ros__parameters: {}\n', "the sections ['sim_bridge']"),
    ('/right/sit_controller:\n  ros__parameters: {}\n', "the sections ['/right/sit_controller']"),
])
def test_a_file_that_would_start_the_node_on_its_defaults_is_refused_naming_it(tmp_path, text, found):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as refused:
        arguments.check_parameter_file(path, '/left/sit_controller')
    assert refused.value.field == path and refused.value.value == found
    line = arguments.refusal_line(refused.value)
    assert path in line and found in line and "'/left/sit_controller'" in line


def test_a_section_without_a_ros_parameters_mapping_is_refused_naming_the_section(tmp_path):
    path = write(tmp_path, 'sit_controller:\n  gains.rho: 8.0\n')
    with pytest.raises(ConfigError) as refused:
        arguments.check_parameter_file(path, '/sit_controller')
    assert refused.value.field == f'{path}: sit_controller'


def test_a_missing_file_is_refused_before_rcl_reads_it(tmp_path):
    argv = ['prog', '--ros-args', '--params-file', str(tmp_path / 'absent.yaml')]
    with pytest.raises(ConfigError) as refused:
        arguments.check_parameter_files(argv, NODE)
    assert arguments.refusal_line(refused.value).startswith(f'cannot read the parameter file {tmp_path}')


def test_the_unreadable_file_problem_names_the_first_file_that_is_not_yaml(tmp_path):
    good = write(tmp_path, 'sit_controller:\n  ros__parameters: {}\n')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sit_controller:\n  ros__parameters: [unclosed\n')
    argv = ['prog', '--ros-args', '--params-file', good, '--params-file', str(bad)]
    assert arguments.parameter_file_paths(argv) == [good, str(bad)]
    problem = arguments.unreadable_file_problem(argv)
    assert problem.startswith(f'cannot read the parameter file {bad}:3:1')       # line and column
    assert arguments.unreadable_file_problem(['prog', '--ros-args', '--params-file', good]) == ''


SPECS = {spec.name: spec for spec in CONTROLLER_NODE_PARAMETERS}


def test_a_live_change_of_a_read_only_parameter_is_refused_with_its_reason():
    refusal = live.live_change_refusal(SPECS, 'state_topic', '/other')
    assert refusal is not None and refusal.field == 'state_topic'
    assert SPECS['state_topic'].read_only_reason in str(refusal)


@pytest.mark.parametrize(('name', 'reason'), [
    ('use_sim_time', live.RCLPY_PARAMETERS['use_sim_time']),
    ('gains.rhoo', "a parameter of this node's table"),
])
def test_a_live_change_of_a_name_outside_the_table_is_refused_naming_it(name, reason):
    refusal = live.live_change_refusal(SPECS, name, 1.0)
    assert refusal is not None and refusal.field == name and reason in str(refusal)


class _Set:
    """One rcl_interfaces Parameter as set_parameters hands it to the callback."""

    name, value = 'diagnostics_period_s', 1.0


def test_a_node_with_no_live_parameters_refuses_any_change():
    result = live.refuse_live_changes(SPECS, [_Set()])
    assert not result.successful and 'diagnostics_period_s' in result.reason


def test_a_node_with_no_live_parameters_accepts_an_empty_set():
    assert live.refuse_live_changes(SPECS, []).successful
