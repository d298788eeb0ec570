"""The parameter-file format: rcl's section matching, the merge order, the errors naming the file."""
import pytest
import yaml

from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import (
    node_parameters,
    parameters_document,
    read_node_parameters,
    read_yaml,
    section_matches,
)


@pytest.mark.parametrize('key, node, applies', [
    ('/**', '/sit_controller', True),
    ('/**', '/left/sit_controller', True),
    ('/*', '/sit_controller', True),
    ('/*', '/left/sit_controller', False),
    ('sit_controller', '/sit_controller', True),
    ('sit_controller', '/left/sit_controller', False),
    ('/sit_controller', '/sit_controller', True),
    ('/left/sit_controller', '/left/sit_controller', True),
    ('/left/sit_controller', '/right/sit_controller', False),
    ('/left/sit_controller', '/sit_controller', False),
    ('/**/sit_controller', '/sit_controller', True),
    ('/**/sit_controller', '/a/b/sit_controller', True),
    ('/**/sit_controller', '/sit_controller_2', False),
    ('/*/sit_controller', '/left/sit_controller', True),
    ('/*/sit_controller', '/sit_controller', False),
    ('/left/*', '/left/sit_controller', True),
    ('/left/*', '/left/a/sit_controller', False),
    ('other_node', '/sit_controller', False),
])
def test_section_key_applies_to_node_as_rcl_matches_it(key, node, applies):
    assert section_matches(key, node) is applies


def _section(**values):
    return {'ros__parameters': values}


def test_matching_sections_merge_in_file_order_the_later_winning():
    # rclpy gives /sit_controller the same from this file (test/ros/test_params_file_rclpy.py)
    document = {'/sit_controller': _section(a=1, g=1), '/**': _section(a=2, b=2),
                'sit_controller': _section(b=3), '/**/sit_controller': _section(g=4), '/other': _section(a=9)}
    assert node_parameters(document, 'sit_controller', 'p.yaml') == {'a': 2, 'g': 4, 'b': 3}


def test_namespaced_node_takes_only_the_sections_matching_its_namespace():
    document = {'/**': _section(a=1), '/left/sit_controller': _section(b=2), '/right/sit_controller': _section(b=3),
                'sit_controller': _section(c=4)}
    assert node_parameters(document, '/left/sit_controller', 'p.yaml') == {'a': 1, 'b': 2}


def test_nested_parameters_are_flattened_to_dotted_names():
    document = {'/**/sit_controller': {'ros__parameters': {'gains': {'rho': 2.0, 'K': [1.0] * 7}}}}
    assert node_parameters(document, 'sit_controller', 'p.yaml') == {'gains.rho': 2.0, 'gains.K': [1.0] * 7}


def test_file_without_a_matching_section_is_refused_naming_the_sections_it_has():
    with pytest.raises(ConfigError) as info:
        node_parameters({'other_node': _section(a=1), '/left/sit_controller': _section(a=2)}, 'sit_controller',
                        'config/p.yaml')
    assert info.value.field == 'config/p.yaml'
    assert "'/sit_controller'" in info.value.allowed and 'other_node' in info.value.value


@pytest.mark.parametrize('document, found', [(None, 'an empty file'), ([1, 2], 'a list, not a mapping')])
def test_document_that_is_not_a_mapping_is_refused_naming_the_file(document, found):
    with pytest.raises(ConfigError) as info:
        node_parameters(document, 'sit_controller', 'p.yaml')
    assert (info.value.field, info.value.value) == ('p.yaml', found)


def test_matching_section_without_ros_parameters_is_refused_naming_the_section():
    with pytest.raises(ConfigError) as info:
        node_parameters({'/**': {'gains': {'rho': 1.0}}}, 'sit_controller', 'p.yaml')
    assert info.value.field == 'p.yaml: /**'


def test_malformed_yaml_is_refused_at_its_file_line_column(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('a:\n  b: [1, 2\n  c: 3\n')
    with pytest.raises(ConfigError, match=r'bad.yaml:3:\d+'):
        read_yaml(path)


def test_written_document_reads_back_to_the_same_parameters(tmp_path):
    flat = {'gains.rho': 2.0, 'gains.K': (1.0,) * 7, 'reference.type': 'hold'}
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump(parameters_document('sit_controller', flat)))
    assert read_node_parameters(path) == {'gains.rho': 2.0, 'gains.K': [1.0] * 7, 'reference.type': 'hold'}
