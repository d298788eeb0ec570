"""The topic names of the controller, the guard, the bridge and franka_ros2: the defaults of every node's
topic parameters and the names the benchmarks and tests use. A node's own topics (`~/...`) resolve under
its name (`/sit_controller/telemetry` for the controller node)."""

STATE_TOPIC = '/franka/joint_states'
"""sensor_msgs/JointState at 1 kHz: franka_ros2's joint_state_broadcaster, the bridge's state."""
COMMAND_TOPIC = '/effort_controller/commands'
"""std_msgs/Float64MultiArray efforts (Nm): the JointGroupEffortController forwarder's input."""
ROBOT_STATE_TOPIC = '/franka_robot_state_broadcaster/robot_state'
"""franka_msgs/FrankaRobotState: the robot's mode and errors."""
DIAGNOSTICS_TOPIC = '/diagnostics'
"""diagnostic_msgs/DiagnosticArray of every node."""
CLOCK_TOPIC = '/clock'
"""rosgraph_msgs/Clock: the bridge's sim time (use_sim_time)."""
TELEMETRY_TOPIC = '~/telemetry'
"""The controller's per-tick std_msgs/Float64MultiArray (layout: ros.loop.telemetry)."""
PARAMETERS_TOPIC = '~/parameters'
"""The controller's std_msgs/String parameter document (ros.parameters.topic)."""


def own_topic(node_name: str, topic: str) -> str:
    """The resolved name of a node's own topic: own_topic('sit_controller', TELEMETRY_TOPIC) is
    '/sit_controller/telemetry' (node_name without a namespace, or fully qualified)."""
    return '/' + node_name.strip('/') + '/' + topic.removeprefix('~/')
