"""`ros2 launch sit_controller sim.launch.py [name:=value ...]`: the simulated cell, the MuJoCo FR3 bridge,
the command guard and the controller (the Foxglove relay with foxglove:=true), as sit_controller.cell's
sim_cell() describes them: its SIM_ARGUMENTS are this file's launch arguments (`ros2 launch -s` lists
them), its CellNodes these Node actions. Ctrl-C: each node's own safe stop (the controller commands zero
and deactivates the forwarder: the robot holds the arm)."""
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from sit_controller import cell


def node_action(node: cell.CellNode) -> Node:
    """The launch_ros Node of a cell node: the package's executable, its namespace (no `name`: a __node remap
    would rename every node of the process, the bridge's action_server too), its
    parameter files then its parameters (as CellNode.ros_args orders them), its own arguments."""
    parameters = [*(str(path) for path in node.params_files), *([dict(node.parameters)] if node.parameters else [])]
    return Node(package=cell.PACKAGE_NAME, executable=node.executable,
                namespace=node.namespace or None, parameters=parameters, arguments=list(node.arguments),
                prefix=' '.join(node.prefix()) or None, output='screen')


def cell_actions(context, *args, **kwargs) -> list:
    """The cell's Node actions from the launch arguments' values."""
    values = {argument.name: LaunchConfiguration(argument.name).perform(context) for argument in cell.SIM_ARGUMENTS}
    return [node_action(node) for node in cell.sim_cell(values)]


def generate_launch_description() -> LaunchDescription:
    """The launch arguments (cell.SIM_ARGUMENTS), then the cell's nodes."""
    return LaunchDescription([
        *(DeclareLaunchArgument(a.name, default_value=a.default, description=a.description)
          for a in cell.SIM_ARGUMENTS),
        OpaqueFunction(function=cell_actions),
    ])
