"""ROS side of the parameter tables: descriptors built from ParamSpec, declaring and reading.

The controller's law parameters live in `sit_controller.core.config.PARAMETERS`; the node-only
parameters (ROS wiring of the controller node and everything of the bridge node) are declared
here with the same `ParamSpec` class, so every validation message reads the same way.

ROS 2 cannot express a range on an array parameter (FloatingPointRange applies to scalars), so
array ranges are stated in the description and enforced by `ParamSpec.coerce` (ConfigError).
Every parameter has a value, so `ros2 param get` / `ros2 param dump` (one GetParameters call for all
names, answered with nothing if any of them is unset) see them all. An empty array (an empty default,
or `[]` in a parameter file, which rcl reads as "not set") is given its typed empty value: `[]`
means "not set" to the core (e.g. reference.start_rad: the measured position at arming).
"""
from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from sit_controller.core.config import ConfigError, ParamSpec
from sit_controller.models import HOME_Q, JOINT_NAMES

_ROS_TYPES = {
    'double': ParameterType.PARAMETER_DOUBLE,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'integer': ParameterType.PARAMETER_INTEGER,
    'integer_array': ParameterType.PARAMETER_INTEGER_ARRAY,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
    'bool': ParameterType.PARAMETER_BOOL,
}
_WIRING = 'topics and loop wiring are fixed for the node lifetime; remap or restart'
_BUILT_AT_START = 'the simulated robot is built at start-up; edit the parameter file and restart'

# --- controller node: ROS wiring, not control law
CONTROLLER_NODE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('state_topic', 'string', '/franka/joint_states',
              'sensor_msgs/JointState input (the robot\'s 1 kHz joint_state_broadcaster topic)',
              read_only_reason=_WIRING),
    ParamSpec('command_topic', 'string', '/effort_controller/commands',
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
              'commands zero and disarms; it re-arms on the next fresh valid state', 1e-3, 10.0),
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
)

# --- bridge node: the simulated FR3 behind franka_ros2's topics
BRIDGE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('mode', 'string', 'lockstep',
              'lockstep: publish state k, wait for its command (deterministic); realtime: wall-clock 1 kHz, '
              'zero-order hold', choices=('lockstep', 'realtime'), read_only_reason=_WIRING),
    ParamSpec('state_topic', 'string', '/franka/joint_states', 'sensor_msgs/JointState output at 1 kHz',
              read_only_reason=_WIRING),
    ParamSpec('command_topic', 'string', '/effort_controller/commands',
              'std_msgs/Float64MultiArray effort input (Nm beyond gravity), fr3_joint1..7 order',
              read_only_reason=_WIRING),
    ParamSpec('arm_prefix', 'string', '', "prefix of the published joint names, e.g. 'left_'",
              read_only_reason=_WIRING),
    ParamSpec('lockstep_timeout_s', 'double', 1.0,
              'lockstep: wall time (s) to wait for the answer to a state before stepping with the held '
              'command (counted as a miss)', 1e-4, 60.0),
    ParamSpec('comms_loss_ticks', 'integer', 20,
              'realtime: consecutive ticks without a new command after which the robot stops '
              '(communication_constraints_violation)', 1, 100000, read_only_reason=_WIRING),
    ParamSpec('duration_s', 'double', 0.0, 'simulated time (s) after which stepping stops; 0 = run forever',
              0.0, 1e6, read_only_reason=_BUILT_AT_START),
    ParamSpec('diagnostics_period_s', 'double', 0.5, 'period of /diagnostics (s, wall clock)', 0.05, 60.0,
              read_only_reason=_WIRING),
    ParamSpec('initial_q_rad', 'double_array', [float(v) for v in HOME_Q], 'initial joint positions (rad)',
              -2 * math.pi, 2 * math.pi, length=(len(JOINT_NAMES),), read_only_reason=_BUILT_AT_START),
    ParamSpec('gravity_compensation', 'bool', True,
              'add gravity compensation like the real robot (commands are torques beyond gravity)',
              read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_mass_kg', 'double', 0.0, 'payload at the flange (kg), unknown to gravity compensation',
              0.0, 20.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_attach_time_s', 'double', 0.0, 'simulated time (s) at which the payload attaches',
              0.0, 1e6, read_only_reason=_BUILT_AT_START),
    ParamSpec('q_noise_std_rad', 'double', 0.0, 'std of Gaussian noise on measured positions (rad)', 0.0, 1.0,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('dq_noise_std_rad_s', 'double', 0.0, 'std of Gaussian noise on measured velocities (rad/s)',
              0.0, 10.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('seed', 'integer', 0, 'seed of the measurement noise', 0, 2**31 - 1,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.start_s', 'double_array', [], 'start (s) of each flange wrench pulse', 0.0, 1e6,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.duration_s', 'double_array', [], 'duration (s) of each pulse', 0.0, 1e6,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.force_n', 'double_array', [],
              'world-frame force (N) of each pulse, 3 values per pulse (empty = no force)', -1e4, 1e4,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.torque_nm', 'double_array', [],
              'world-frame torque (Nm) of each pulse, 3 values per pulse (empty = no torque)', -1e4, 1e4,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('suspended_load_mass_kg', 'double', 0.0, 'load hanging from the flange on a cable (kg); 0 = none',
              0.0, 50.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('cable_length_m', 'double', 0.3, 'length of the suspended load\'s cable (m)', 0.01, 5.0,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('clock_every_ticks', 'integer', 1,
              '/clock is published every this many ticks (1 = every step); a controller on use_sim_time '
              'needs it only for its stale-state check, and each /clock message wakes its executor',
              1, 1000, read_only_reason=_WIRING),
    ParamSpec('results_path', 'string', '',
              "JSON file written when stepping ends and at exit with the loop statistics (latency state -> "
              "command, command rate and period, deadline misses, CPU time); '' = none",
              read_only_reason=_WIRING),
)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ParameterDescriptor of a spec: type, description (with units and allowed values), range
    for scalars (arrays state theirs in the description), read_only with the reason."""
    description = spec.description
    if spec.kind.endswith('_array') and (spec.low is not None or spec.high is not None):
        description += f' [each element in [{spec.low}, {spec.high}]]'
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.kind], description=description,
                            read_only=spec.read_only)
    constraints = [f'allowed: {spec.allowed()}']
    if spec.read_only:
        constraints.append(f'read-only: {spec.read_only_reason}')
    d.additional_constraints = '; '.join(constraints)
    if spec.kind == 'double' and spec.low is not None and spec.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high))]
    elif spec.kind == 'integer' and spec.low is not None and spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    return d


def _default_for_declare(spec: ParamSpec) -> Any:
    if spec.kind.endswith('_array') and len(spec.default) == 0:
        return Parameter.Type(_ROS_TYPES[spec.kind])     # typed; the empty value is set after declaring
    return list(spec.default) if spec.kind.endswith('_array') else spec.default


def declare(node, specs: Iterable[ParamSpec]) -> None:
    """Declare every spec on the node (a --params-file override wins over the default); an array left
    unset (empty default, or `[]` in the file) gets its typed empty value.

    Raises ConfigError naming the parameter when an override has the wrong type or is out of the
    declared range (rclpy's exceptions carry no allowed set).
    """
    for spec in specs:
        try:
            parameter = node.declare_parameter(spec.name, _default_for_declare(spec), descriptor(spec))
        except Exception as err:  # rclpy: InvalidParameterTypeException / InvalidParameterValueException
            override = getattr(node, '_parameter_overrides', {}).get(spec.name)
            value = override.value if override is not None else spec.default
            raise ConfigError(spec.name, value, f'{spec.allowed()} ({type(err).__name__})') from err
        if spec.kind.endswith('_array') and parameter.type_ == Parameter.Type.NOT_SET:
            # rclpy infers a value's type, and [] has none (it would become a byte array): the
            # typed empty array goes in directly, as declare_parameter would store it
            node._parameters[spec.name] = Parameter(spec.name, Parameter.Type(_ROS_TYPES[spec.kind]), [])


def from_ros(spec: ParamSpec, value: Any) -> Any:
    """A parameter value as the spec expects it (unset or empty arrays -> the empty list)."""
    if value is None:
        return [] if spec.kind.endswith('_array') else spec.default
    if spec.kind.endswith('_array'):
        return list(value)
    return value


def read(node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """{name: value} of the declared specs, validated by ParamSpec.coerce (raises ConfigError)."""
    values = {}
    for spec in specs:
        parameter = node.get_parameter_or(spec.name, None)
        raw = from_ros(spec, None if parameter is None else parameter.value)
        values[spec.name] = spec.coerce(raw)
    return values


def ros_parameters_document(node_name: str, flat: Mapping[str, Any]) -> dict:
    """{node_name: {ros__parameters: nested}} from flat dotted names; numpy arrays become lists,
    empty arrays are left out (ROS parameter files cannot type them; the defaults are empty)."""
    nested: dict[str, Any] = {}
    for name, value in flat.items():
        if hasattr(value, 'tolist'):
            value = value.tolist()
        if isinstance(value, tuple):
            value = list(value)
        if isinstance(value, list) and not value:
            continue
        *parents, leaf = name.split('.')
        section = nested
        for key in parents:
            section = section.setdefault(key, {})
        section[leaf] = value
    return {node_name: {'ros__parameters': nested}}


def check_no_unknown_parameters(node) -> None:
    """Refuse parameter overrides (--params-file, -p) naming no declared parameter: rclpy ignores
    them silently, so a typo ('gains.rhoo') would run with the default. ConfigError names the
    closest declared name. Call after declaring every parameter."""
    declared = set(node._parameters)
    for name, parameter in sorted(getattr(node, '_parameter_overrides', {}).items()):
        if name in declared or name.startswith('qos_overrides.'):
            continue
        close = difflib.get_close_matches(name, sorted(declared), n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"see 'ros2 param list /{node.get_name()}'"
        raise ConfigError(name, parameter.value, f'a declared parameter name ({hint})')
