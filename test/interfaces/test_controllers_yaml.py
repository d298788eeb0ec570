"""config/franka_ros2_controllers.yaml, as franka.launch.py's controllers_yaml, configures the
controller manager and the controllers with and without a namespace. The file goes through rcl's
YAML parser and rcl's node-name matching: nodes named as ros2_control names them, in a context
whose arguments carry `--params-file` (as ros2_control_node gets it from the launch file), take
their parameter overrides from it."""
import pytest
import rclpy
from rclpy.context import Context

from ros_helpers import JOINTS, ROOT, next_domain_id

CONTROLLERS_YAML = ROOT / 'config' / 'franka_ros2_controllers.yaml'
# what franka.launch.py spawns (franka_ros2 jazzy v3.4.0) and what sit_controller commands through
CONTROLLER_TYPES = {
    'joint_state_broadcaster': 'joint_state_broadcaster/JointStateBroadcaster',
    'franka_robot_state_broadcaster': 'franka_robot_state_broadcaster/FrankaRobotStateBroadcaster',
    'effort_controller': 'effort_controllers/JointGroupEffortController',
}
pytestmark = pytest.mark.ros


def parameters_of(params_file, node_name: str, namespace: str) -> dict:
    """The parameter overrides rcl gives node `namespace/node_name` from params_file."""
    context = Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params_file)], context=context,
               domain_id=next_domain_id())
    try:
        node = rclpy.create_node(node_name, namespace=namespace, context=context,
                                 automatically_declare_parameters_from_overrides=True)
        try:
            return {name: parameter.value for name, parameter in node.get_parameters_by_prefix('').items()}
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize('namespace', ['/', '/NS', '/robot_1/arm'])
def test_controller_manager_section_holds_every_controller_with_its_settings(namespace):
    parameters = parameters_of(CONTROLLERS_YAML, 'controller_manager', namespace)
    types = {name: parameters.get(f'{name}.type') for name in CONTROLLER_TYPES}
    assert types == CONTROLLER_TYPES
    assert parameters['update_rate'] == 1000
    assert parameters['franka_robot_state_broadcaster.state_interfaces'] == 'robot_state'


@pytest.mark.parametrize('namespace', ['/', '/NS'])
def test_the_controllers_find_their_own_parameters(namespace):
    assert parameters_of(CONTROLLERS_YAML, 'effort_controller', namespace)['joints'] == JOINTS
    assert parameters_of(CONTROLLERS_YAML, 'franka_robot_state_broadcaster', namespace)[
        'convenience_publish_rate'] == 1000


def test_a_file_keyed_by_node_name_misses_the_namespaced_controller_manager(tmp_path):
    """What the check above guards against: the same contents keyed `controller_manager:` instead
    of `/**:` reach /controller_manager but leave /NS/controller_manager without any type."""
    text = CONTROLLERS_YAML.read_text()
    body = text[text.index('/**:\n') + len('/**:\n'):]
    keyed_by_name = tmp_path / 'controllers.yaml'
    keyed_by_name.write_text(''.join(line[2:] + '\n' for line in body.splitlines()))
    assert parameters_of(keyed_by_name, 'controller_manager', '/')['effort_controller.type'] == \
        CONTROLLER_TYPES['effort_controller']
    assert 'effort_controller.type' not in parameters_of(keyed_by_name, 'controller_manager', '/NS')
