"""The cell's nodes, in one place: which executable each node of the simulated cell and of the robot
cell runs, with which parameter files, parameters, remaps and arguments, in start order (stdlib only).

launch/sim.launch.py and launch/robot.launch.py declare `SIM_ARGUMENTS` / `ROBOT_ARGUMENTS` and build
their actions from `sim_cell()` / `robot_cell()`; a test starts the same nodes as processes from the same
`CellNode`s (`ros_args()`), and the static test checks every executable and file they name.

    sim cell    sim_bridge (the robot), command_guard, sit_controller, [foxglove_relay]
    robot cell  franka_bringup franka.launch.py (controllers_yaml: config/franka_ros2_controllers.yaml),
                controller_manager's spawner of the forwarder, then command_guard and sit_controller

A namespace puts every node of the cell under it and moves the topics and the controller manager with
it, as franka_bringup's `namespace:=NS` does: /NS/franka/joint_states, /NS/effort_controller/commands,
/NS/controller_manager. Launch arguments are strings (what `ros2 launch ... name:=value` gives);
`parse_bool` reads the booleans as rcl reads `-p name:=true`.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

from sit_controller import paths
from sit_controller.contract.topics import COMMAND_TOPIC, ROBOT_STATE_TOPIC, STATE_TOPIC
from sit_controller.paths import config_dir

PACKAGE_NAME = paths.PACKAGE_NAME               # the ROS package whose executables the launch files run
BRIDGE, CONTROLLER, GUARD, RELAY = 'sim_bridge', 'sit_controller', 'command_guard', 'foxglove_relay'
CONTROLLER_MANAGER = '/controller_manager'
FORWARDER = 'effort_controller'                  # the forwarder's name in config/franka_ros2_controllers.yaml
ROBOT_CONTROLLERS_YAML = 'franka_ros2_controllers.yaml'
FRANKA_BRINGUP = ('franka_bringup', 'launch/franka.launch.py')     # (package, file in its share directory)
SPAWNER = ('controller_manager', 'spawner')                        # (package, executable)
SPAWNER_TIMEOUT_S = '30'                         # --controller-manager-timeout, as franka_bringup's spawners

MAX_CONTROLLER_PRIORITY = 97     # below franka_ros2's controller_manager (98); the guard one above the controller
LOCKSTEP_GUARD_TIMEOUT_S = 1.0   # the guard's wall-clock watchdog over a lockstep bridge, which may stall (its maximum)

Value = bool | int | float | str


@dataclasses.dataclass(frozen=True)
class LaunchArgument:
    """A launch argument: its name, default (a string, as on the command line) and description."""

    name: str
    default: str
    description: str


@dataclasses.dataclass(frozen=True)
class CellNode:
    """One node of the cell: the node's name, the package's executable (a console script of setup.py) and
    its module (`python -m`), parameter files (in order), parameters over them, its namespace and non-ROS
    command-line arguments."""

    name: str
    executable: str
    module: str
    params_files: tuple[Path, ...] = ()
    parameters: Mapping[str, Value] = dataclasses.field(default_factory=dict)
    namespace: str = ''
    arguments: tuple[str, ...] = ()
    fifo_priority: int = 0       # SCHED_FIFO priority of the process (`chrt -f`, as on a robot PC); 0: none

    def prefix(self) -> list[str]:
        """The command prefix that starts the process at its priority (`chrt -f P`; none for 0)."""
        return ['chrt', '-f', str(self.fifo_priority)] if self.fifo_priority > 0 else []

    def ros_args(self) -> list[str]:
        """The command line after `--ros-args` that starts this node as launch_ros's Node action does:
        each --params-file, then each `-p name:=value`, then the namespace (`-r __ns:=/NS`)."""
        args = [arg for path in self.params_files for arg in ('--params-file', str(path))]
        for name, value in self.parameters.items():
            args += ['-p', f'{name}:={parameter_text(value)}']
        if self.namespace:
            args += ['-r', f'__ns:={self.namespace}']
        return args


def parameter_text(value: Value) -> str:
    """A value as `-p name:=value` writes it for rcl's YAML reading: true/false, a float with its point."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_bool(name: str, text: str) -> bool:
    """A boolean launch argument: true/false in any case (ValueError naming the argument otherwise)."""
    lowered = text.strip().lower()
    if lowered not in ('true', 'false'):
        raise ValueError(f"launch argument {name}:='{text}': allowed true or false")
    return lowered == 'true'


def namespaced(namespace: str, name: str) -> str:
    """An absolute name moved under a namespace: ('left', '/franka/joint_states') -> '/left/franka/joint_states'."""
    ns = namespace.strip('/')
    return f'/{ns}{name}' if ns else name


def _config(name: str) -> str:
    return str(config_dir() / name)


SIM_ARGUMENTS: tuple[LaunchArgument, ...] = (
    LaunchArgument('params_file', _config('controller_joint_space.yaml'), "the controller's parameter file"),
    LaunchArgument('bridge_params_file', _config('sim_bridge.yaml'), "the simulated robot's parameter file"),
    LaunchArgument('mode', 'realtime', "the bridge's mode: realtime (1 kHz of wall clock) or lockstep (it waits "
                                       "for each state's command: deterministic)"),
    LaunchArgument('use_sim_time', 'true', "the controller's clock: the bridge's /clock (true) or the wall clock"),
    LaunchArgument('namespace', '', 'every node, topic and the controller manager under this namespace'),
    LaunchArgument('controller_active_at_start', 'true',
                   'the forwarder active from the start; false: the robot stopped, holding the arm, until the '
                   "controller's ~/rearm starts it (spawner --inactive)"),
    LaunchArgument('foxglove', 'false', 'also start the Foxglove relay (ws://127.0.0.1:8765)'),
    LaunchArgument('log', 'false', "the controller's bag (log.enabled): states, commands, telemetry, parameters"),
    LaunchArgument('log_path', '', "the bag's directory (log.path); '' = ./sit_controller_<UTC date-time>"),
)

ROBOT_ARGUMENTS: tuple[LaunchArgument, ...] = (
    LaunchArgument('robot_ip', '172.16.0.3', "the robot's hostname or IP address (franka_bringup's robot_ip)"),
    LaunchArgument('arm_id', 'fr3', "the arm's type, franka_bringup's robot_type"),
    LaunchArgument('params_file', _config('controller_joint_space.yaml'), "the controller's parameter file"),
    LaunchArgument('controllers_yaml', _config(ROBOT_CONTROLLERS_YAML),
                   "ros2_control_node's controllers.yaml: franka_bringup's controllers and the forwarder"),
    LaunchArgument('namespace', '', "the robot's namespace (franka_bringup's namespace), the nodes under it"),
    LaunchArgument('controller_active_at_start', 'true',
                   "the forwarder activated by the spawner; false: spawner --inactive, the robot held until "
                   "the controller's ~/rearm"),
    LaunchArgument('log', 'false', "the controller's bag (log.enabled)"),
    LaunchArgument('log_path', '', "the bag's directory (log.path)"),
    LaunchArgument('fifo_priority', '10',
                   "the controller's SCHED_FIFO priority (chrt -f), the guard's one above it, as on the robot PC "
                   '(needs an rtprio limit, as franka_ros2 does for its own threads); 0: none'),
)


def defaults(arguments: tuple[LaunchArgument, ...]) -> dict[str, str]:
    """{name: default} of a table of launch arguments."""
    return {argument.name: argument.default for argument in arguments}


def _wiring(namespace: str) -> dict[str, Value]:
    """The topic and controller-manager parameters of every node under a namespace ({} without one: the
    parameter files and the defaults decide)."""
    if not namespace.strip('/'):
        return {}
    return {'state_topic': namespaced(namespace, STATE_TOPIC), 'command_topic': namespaced(namespace, COMMAND_TOPIC),
            'controller_manager': namespaced(namespace, CONTROLLER_MANAGER)}


def controller_node(params_files: tuple[Path, ...] = (), parameters: Mapping[str, Value] | None = None,
                    namespace: str = '') -> CellNode:
    """The controller node (sit_controller.ros.controller_node) with these parameter files and parameters."""
    return CellNode(CONTROLLER, 'controller_node', 'sit_controller.ros.controller_node', params_files,
                    dict(parameters or {}), namespace)


def bridge_node(params_files: tuple[Path, ...] = (), parameters: Mapping[str, Value] | None = None,
                namespace: str = '') -> CellNode:
    """The simulated robot (sim_bridge.bridge_node) with these parameter files and parameters."""
    return CellNode(BRIDGE, 'sim_bridge', 'sim_bridge.bridge_node', params_files, dict(parameters or {}), namespace)


def _controller(args: Mapping[str, str], wiring: Mapping[str, Value], extra: Mapping[str, Value]) -> CellNode:
    parameters: dict[str, Value] = {**extra, **wiring, 'log.enabled': parse_bool('log', args['log'])}
    if args['log_path']:
        parameters['log.path'] = args['log_path']
    return controller_node((Path(args['params_file']),), parameters, _namespace(args['namespace']))


def _guard(args: Mapping[str, str], wiring: Mapping[str, Value]) -> CellNode:
    parameters: dict[str, Value] = {key: value for key, value in wiring.items() if key != 'state_topic'}
    if args.get('mode') == 'lockstep':
        parameters['command_timeout_s'] = LOCKSTEP_GUARD_TIMEOUT_S
    return CellNode(GUARD, 'command_guard', 'sit_controller.ros.command_guard', (), parameters,
                    _namespace(args['namespace']))


def _namespace(text: str) -> str:
    ns = text.strip('/')
    return f'/{ns}' if ns else ''


def sim_cell(arguments: Mapping[str, str] | None = None) -> list[CellNode]:
    """The simulated cell's nodes in start order (the robot first, then its watchdog, then the controller,
    then the relay if asked), from launch arguments (SIM_ARGUMENTS; missing ones take their defaults)."""
    args = {**defaults(SIM_ARGUMENTS), **(arguments or {})}
    namespace, wiring = _namespace(args['namespace']), _wiring(args['namespace'])
    bridge_parameters: dict[str, Value] = {
        'mode': args['mode'],
        'controller_active_at_start': parse_bool('controller_active_at_start', args['controller_active_at_start']),
        **{key: value for key, value in wiring.items() if key != 'controller_manager'}}
    if namespace:
        bridge_parameters['robot_state_topic'] = namespaced(namespace, ROBOT_STATE_TOPIC)
    nodes = [bridge_node((Path(args['bridge_params_file']),), bridge_parameters, namespace),
             _guard(args, wiring),
             _controller(args, wiring, {'use_sim_time': parse_bool('use_sim_time', args['use_sim_time'])})]
    if parse_bool('foxglove', args['foxglove']):
        topics = {'state_topic': STATE_TOPIC, 'command_topic': COMMAND_TOPIC, **wiring}
        nodes.append(CellNode(RELAY, 'foxglove_relay', 'sit_controller.ros.foxglove_relay', (), {}, namespace,
                              ('--state-topic', str(topics['state_topic']),
                               '--command-topic', str(topics['command_topic']),
                               '--controller', namespaced(namespace, '/' + CONTROLLER))))
    return nodes


@dataclasses.dataclass(frozen=True)
class RobotCell:
    """The robot cell: franka_bringup's franka.launch.py with its launch arguments, the spawner's arguments
    (controller_manager's `spawner`, in the robot's namespace), then the nodes started once it has exited."""

    bringup_arguments: Mapping[str, str]
    spawner_arguments: tuple[str, ...]
    namespace: str
    nodes: tuple[CellNode, ...]


def robot_cell(arguments: Mapping[str, str] | None = None) -> RobotCell:
    """The robot cell from launch arguments (ROBOT_ARGUMENTS; missing ones take their defaults): the robot
    (franka.launch.py with our controllers.yaml), the forwarder spawned as franka_bringup spawns its
    controllers (`spawner NAME --controller-manager-timeout 30`, `--inactive` when it is not to be active
    at start), then the command guard and the controller (no use_sim_time: the robot's clock is the wall's)."""
    args = {**defaults(ROBOT_ARGUMENTS), **(arguments or {})}
    namespace, wiring = _namespace(args['namespace']), _wiring(args['namespace'])
    bringup = {'robot_ip': args['robot_ip'], 'robot_type': args['arm_id'], 'namespace': namespace.strip('/'),
               'controllers_yaml': args['controllers_yaml']}
    spawner = [FORWARDER, '--controller-manager-timeout', SPAWNER_TIMEOUT_S]
    if not parse_bool('controller_active_at_start', args['controller_active_at_start']):
        spawner.append('--inactive')
    text = args['fifo_priority']
    priority = int(text) if text.strip().isdigit() else -1
    if not 0 <= priority <= MAX_CONTROLLER_PRIORITY:
        raise ValueError(f"launch argument fifo_priority:='{text}': allowed an integer in 0..{MAX_CONTROLLER_PRIORITY}")
    guard = dataclasses.replace(_guard(args, wiring), fifo_priority=priority + 1 if priority else 0)
    controller = dataclasses.replace(_controller(args, wiring, {}), fifo_priority=priority)
    return RobotCell(bringup, tuple(spawner), namespace, (guard, controller))
