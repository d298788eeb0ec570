"""`ros2 launch sit_controller robot.launch.py robot_ip:=<ip> [name:=value ...]`: the controller on a real
FR3, as sit_controller.cell's robot_cell() describes it: franka_bringup's franka.launch.py with
config/franka_ros2_controllers.yaml (controller_manager, the broadcasters and the forwarder's type), the
forwarder spawned by controller_manager's `spawner` as franka_bringup spawns its controllers, then, once
the spawner has succeeded, the command guard and the controller (ROBOT_ARGUMENTS are the launch arguments).
A spawner that fails ends the launch: no controller commands a forwarder that is not there."""
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    IncludeLaunchDescription,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from launch import LaunchDescription
from sit_controller import cell


def node_action(node: cell.CellNode) -> Node:
    """The launch_ros Node of a cell node: the package's executable, its namespace (no `name`: a __node remap
    would rename every node of the process, the bridge's action_server too), its
    parameter files then its parameters, its own arguments."""
    parameters = [*(str(path) for path in node.params_files), *([dict(node.parameters)] if node.parameters else [])]
    return Node(package=cell.PACKAGE_NAME, executable=node.executable,
                namespace=node.namespace or None, parameters=parameters, arguments=list(node.arguments),
                prefix=' '.join(node.prefix()) or None, output='screen')


def cell_actions(context, *args, **kwargs) -> list:
    """franka.launch.py, the spawner, and the guard and the controller started when the spawner exits with 0."""
    values = {argument.name: LaunchConfiguration(argument.name).perform(context) for argument in cell.ROBOT_ARGUMENTS}
    robot = cell.robot_cell(values)
    package, path = cell.FRANKA_BRINGUP
    bringup = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(PathJoinSubstitution([FindPackageShare(package), path])),
        launch_arguments=list(robot.bringup_arguments.items()))
    spawner = Node(package=cell.SPAWNER[0], executable=cell.SPAWNER[1], namespace=robot.namespace or None,
                   arguments=list(robot.spawner_arguments), output='screen')
    nodes = [node_action(node) for node in robot.nodes]

    def after_spawner(event, _context):
        if event.returncode == 0:
            return nodes
        return [LogInfo(msg=f'spawner {cell.FORWARDER} failed (exit code {event.returncode}): not starting the '
                            'controller'), EmitEvent(event=Shutdown(reason='the forwarder was not spawned'))]

    return [bringup, spawner, RegisterEventHandler(OnProcessExit(target_action=spawner, on_exit=after_spawner))]


def generate_launch_description() -> LaunchDescription:
    """The launch arguments (cell.ROBOT_ARGUMENTS), then the robot, the spawner and the cell's nodes."""
    return LaunchDescription([
        *(DeclareLaunchArgument(a.name, default_value=a.default, description=a.description)
          for a in cell.ROBOT_ARGUMENTS),
        OpaqueFunction(function=cell_actions),
    ])
