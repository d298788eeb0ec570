"""The node-only parameter tables (ROS wiring, not control law): the controller node's and the
command guard's. ParamSpecs like the law's (sit_controller.core.parameters.PARAMETERS); ros.parameters.declaration
declares and reads them."""
from __future__ import annotations

from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.core.param_spec import ParamSpec
from sit_controller.models import JOINT_NAMES

_WIRING = 'topics and loop wiring are fixed for the node lifetime; remap or restart'
_WATCHDOG = 'the stale-state watchdog is fixed for the node lifetime; edit the parameter file and restart'

# --- the robot's stop through the controller manager (ros.robot_stop.forwarder_switch): the controller's at a latched
# fault, the guard's when the commands stop
ROBOT_STOP_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('controller_manager', 'string', '/controller_manager',
              "the controller manager whose switch_controller stops the robot (deactivates controller_name)",
              read_only_reason=_WIRING),
    ParamSpec('controller_name', 'string', 'effort_controller',
              'the forwarder the stop deactivates (its name in the controllers.yaml)', read_only_reason=_WIRING),
    ParamSpec('switch_timeout_s', 'double', 0.1,
              'wall time (s) to wait for switch_controller to answer; no answer: the stop is the zero command',
              0.005, 10.0, read_only_reason=_WIRING),
)

# --- controller node: ROS wiring, not control law
CONTROLLER_NODE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('state_topic', 'string', STATE_TOPIC,
              'sensor_msgs/JointState input (the robot\'s 1 kHz joint_state_broadcaster topic)',
              read_only_reason=_WIRING),
    ParamSpec('command_topic', 'string', COMMAND_TOPIC,
              'std_msgs/Float64MultiArray effort output (Nm), in joint_names order (ros2_control forwarder)',
              read_only_reason=_WIRING),
    ParamSpec('arm_prefix', 'string', '',
              "prefix of the joint names in JointState, e.g. 'left_' for left_fr3_joint1",
              read_only_reason=_WIRING),
    ParamSpec('loop_mode', 'string', 'on_state',
              'on_state: one command per state message; timer: a timer at control_period_s on the latest state',
              choices=('on_state', 'timer'), read_only_reason=_WIRING),
    ParamSpec('state_timeout_s', 'double', 0.02,
              'state age (s, node clock: sim time under use_sim_time) after which the controller '
              'commands zero and disarms; it re-arms on the next fresh valid state', 1e-3, 10.0,
              read_only_reason=_WATCHDOG),
    ParamSpec('diagnostics_period_s', 'double', 0.5, 'period of /diagnostics (s, wall clock)', 0.05, 60.0,
              read_only_reason=_WIRING),
    ParamSpec('log.enabled', 'bool', False,
              'write a rosbag2 (MCAP) bag of states, commands, telemetry and parameters (docs/logging.md)',
              read_only_reason=_WIRING),
    ParamSpec('log.path', 'string', '',
              "bag directory (must not exist or be empty); '' = ./sit_controller_<UTC date-time>",
              read_only_reason=_WIRING),
    ParamSpec('executor', 'string', 'fast',
              'fast: a dedicated loop takes serialized states and publishes serialized commands (parameters, '
              'services and diagnostics on an executor thread); stock: rclpy SingleThreadedExecutor callbacks '
              '(the reference path; docs/realtime.md)', choices=('fast', 'stock'), read_only_reason=_WIRING),
    ParamSpec('results_path', 'string', '',
              "JSON file written at exit with the node path timing (state taken -> command published); '' = none",
              read_only_reason=_WIRING),
    ParamSpec('spin_before_state_us', 'double', 0.0,
              'executor fast: from this long (us) before the next state is due (control_period_s after the last '
              'one) the loop polls for it instead of sleeping in rcl_wait: lower latency and fewer misses for up '
              'to this much CPU per period (a robot PC with an isolated core; docs/realtime.md); 0 = off',
              0.0, 900.0, read_only_reason=_WIRING),
    *ROBOT_STOP_PARAMETERS,
)

# --- command guard node: the robot's stop when the controller's commands stop (the forwarder deactivated;
# zero on its topic where no controller manager answers)
GUARD_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('command_topic', 'string', COMMAND_TOPIC,
              "the forwarder's std_msgs/Float64MultiArray effort topic (the controller's command_topic)",
              read_only_reason=_WIRING),
    ParamSpec('command_timeout_s', 'double', 0.01,
              'wall time (s) after the last non-zero command the forwarder would apply after which the robot is '
              'stopped (the forwarder deactivated, zero where no controller manager answers: the forwarder holds '
              'the last command for ever)', 0.002, 1.0, read_only_reason=_WATCHDOG),
    ParamSpec('joint_count', 'integer', len(JOINT_NAMES),
              'number of efforts in a command the forwarder applies (its joints parameter)', 1, 64,
              read_only_reason=_WIRING),
    *ROBOT_STOP_PARAMETERS,
    ParamSpec('diagnostics_period_s', 'double', 0.5, 'period of /diagnostics (s, wall clock)', 0.05, 60.0,
              read_only_reason=_WIRING),
)
