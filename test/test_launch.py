"""The launch files, checked without launch (not on PyPI): every executable they name is a console script
of setup.py running that node's module, every parameter file exists, and every launch argument's default
parses with the node's own parameter tables (core.params_file's sections, the law's ControllerConfig, the
node wiring's, the guard's and the bridge's ParamSpecs). The node lists come from sit_controller.cell,
which the launch files import; their syntax tree shows they take every node and argument from it."""
import ast
import dataclasses
from pathlib import Path

import pytest

from sim_bridge.params import BRIDGE_PARAMETERS, plant_from_parameters
from sit_controller import cell
from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import PARAMETERS
from sit_controller.core.params_file import read_node_parameters, read_yaml
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS, GUARD_PARAMETERS

from ros_helpers import ROOT

LAUNCH = ROOT / 'launch'
RCLPY_BUILTINS = ('use_sim_time',)         # declared by rclpy on every node
VARIANTS = [{}, {'mode': 'lockstep', 'use_sim_time': 'false'}, {'namespace': 'left'},
            {'foxglove': 'true', 'log': 'true', 'log_path': '/tmp/bag', 'controller_active_at_start': 'false'}]


def console_scripts() -> dict[str, str]:
    """setup.py's console_scripts: {name: 'module:function'} (read from its syntax tree)."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict) and any(isinstance(k, ast.Constant) and k.value == 'console_scripts'
                                              for k in node.keys):
            lines = ast.literal_eval(node.values[0])
            return {name.strip(): target.strip() for name, target in (line.split('=') for line in lines)}
    raise AssertionError('setup.py has no console_scripts')


def _coerce(specs, flat: dict) -> dict:
    """{name: value} as declaration.read gives it: each spec's value (or default) through ParamSpec.coerce."""
    return {spec.name: spec.coerce(flat.get(spec.name, spec.default)) for spec in specs}


def node_values(node: cell.CellNode) -> dict:
    """The node's parameters as it reads them: its files' matching sections (rcl's rules, under its
    namespace) merged in order, its parameters over them; ConfigError for an unknown name or a value its
    tables refuse (the checks the node makes before it does anything)."""
    name = f'{node.namespace}/{node.name}'
    flat: dict = {}
    for path in node.params_files:
        flat.update(read_node_parameters(path, name))
    flat.update(node.parameters)
    tables = {cell.CONTROLLER: (PARAMETERS, CONTROLLER_NODE_PARAMETERS), cell.GUARD: (GUARD_PARAMETERS,),
              cell.BRIDGE: (BRIDGE_PARAMETERS,), cell.RELAY: ()}[node.name]
    known = {spec.name for specs in tables for spec in specs} | set(RCLPY_BUILTINS)
    for key, value in flat.items():
        if key not in known:
            raise ConfigError(key, value, f'a declared parameter of {name}')
    if node.name == cell.CONTROLLER:
        law = {key: value for key, value in flat.items() if key in {spec.name for spec in PARAMETERS}}
        ControllerConfig.from_parameters(law)
        return _coerce(CONTROLLER_NODE_PARAMETERS, flat)
    values = {}
    for specs in tables:
        values.update(_coerce(specs, flat))
    if node.name == cell.BRIDGE:
        plant_from_parameters(values)
    return values


def problems(nodes) -> list[str]:
    """What a cell's nodes name that does not exist: an executable that is no console script (or runs
    another module), a parameter file that is not a file."""
    scripts, found = console_scripts(), []
    for node in nodes:
        target = scripts.get(node.executable)
        if target is None:
            found.append(f'{node.name}: executable {node.executable!r} is not a console script of setup.py')
        elif target.split(':')[0] != node.module:
            found.append(f'{node.name}: {node.executable!r} runs {target}, not {node.module}')
        found += [f'{node.name}: no parameter file {path}' for path in node.params_files if not Path(path).is_file()]
    return found


def every_node():
    for variant in VARIANTS:
        yield from cell.sim_cell(variant)
    for variant in ({}, {'namespace': 'left', 'controller_active_at_start': 'false'}):
        yield from cell.robot_cell(variant).nodes


def test_everything_the_launch_files_name_exists():
    assert problems(every_node()) == []
    assert Path(cell.robot_cell().bringup_arguments['controllers_yaml']).is_file()


def test_the_check_fails_for_a_missing_executable_or_parameter_file(tmp_path):
    bridge, guard, controller = cell.sim_cell()
    broken = [dataclasses.replace(guard, executable='no_such_guard'),
              dataclasses.replace(controller, params_files=(tmp_path / 'missing.yaml',)),
              dataclasses.replace(bridge, module='sit_controller.ros.controller_node')]
    found = problems(broken)
    assert len(found) == 3, found
    assert "'no_such_guard' is not a console script" in found[0]
    assert 'missing.yaml' in found[1] and 'not sit_controller.ros.controller_node' in found[2]


@pytest.mark.parametrize('variant', VARIANTS, ids=lambda v: ','.join(v) or 'defaults')
def test_sim_launch_arguments_parse_with_each_nodes_parameter_tables(variant):
    nodes = cell.sim_cell(variant)
    values = {node.name: node_values(node) for node in nodes}
    assert [node.name for node in nodes][:3] == [cell.BRIDGE, cell.GUARD, cell.CONTROLLER]   # the robot first
    args = {**cell.defaults(cell.SIM_ARGUMENTS), **variant}
    assert values[cell.BRIDGE]['mode'] == args['mode']
    assert values[cell.BRIDGE]['controller_active_at_start'] == (args['controller_active_at_start'] == 'true')
    assert values[cell.CONTROLLER]['log.enabled'] == (args['log'] == 'true')
    topics = {name: values[name]['command_topic'] for name in (cell.BRIDGE, cell.GUARD, cell.CONTROLLER)}
    assert len(set(topics.values())) == 1, topics        # one command topic, whatever the namespace
    assert values[cell.BRIDGE]['state_topic'] == values[cell.CONTROLLER]['state_topic']
    assert values[cell.GUARD]['controller_manager'] == values[cell.CONTROLLER]['controller_manager']
    if args['namespace']:
        assert values[cell.CONTROLLER]['controller_manager'] == f"/{args['namespace']}/controller_manager"
        assert all(topic.startswith(f"/{args['namespace']}/") for topic in topics.values())


def test_a_launch_argument_the_node_refuses_fails_the_check():
    with pytest.raises(ConfigError, match='mode'):
        node_values(cell.sim_cell({'mode': 'fast'})[0])
    with pytest.raises(ValueError, match='use_sim_time'):
        cell.sim_cell({'use_sim_time': 'yes'})


HELD_ROBOT = {'robot_ip': '192.0.2.1', 'arm_id': 'fr3', 'controller_active_at_start': 'false'}


def test_robot_launch_arguments_reach_franka_bringup():
    robot = cell.robot_cell(HELD_ROBOT)
    assert robot.bringup_arguments['robot_ip'] == '192.0.2.1' and robot.bringup_arguments['robot_type'] == 'fr3'


def test_robot_launch_arguments_parse_with_each_nodes_parameter_tables():
    robot = cell.robot_cell(HELD_ROBOT)
    assert [node.name for node in robot.nodes] == [cell.GUARD, cell.CONTROLLER]
    for node in robot.nodes:
        node_values(node)
    assert 'use_sim_time' not in robot.nodes[1].parameters      # the robot's clock is the wall's


def test_the_forwarder_is_spawned_as_franka_bringup_spawns_its_controllers():
    robot = cell.robot_cell(HELD_ROBOT)
    assert robot.spawner_arguments[0] == cell.FORWARDER and '--inactive' in robot.spawner_arguments
    assert '--inactive' not in cell.robot_cell().spawner_arguments
    manager = read_yaml(robot.bringup_arguments['controllers_yaml'])['/**']['controller_manager']['ros__parameters']
    assert manager[cell.FORWARDER]['type'] == 'effort_controllers/JointGroupEffortController'   # what it spawns


def test_the_robot_cells_guard_runs_one_fifo_priority_above_its_controller():
    guard, controller = cell.robot_cell(HELD_ROBOT).nodes       # the watchdog above the controller
    assert controller.prefix() == ['chrt', '-f', '10'] and guard.prefix() == ['chrt', '-f', '11']
    assert [n.prefix() for n in cell.robot_cell({'fifo_priority': '0'}).nodes] == [[], []]
    with pytest.raises(ValueError, match='fifo_priority'):
        cell.robot_cell({'fifo_priority': '98'})
    assert all(node.prefix() == [] for node in cell.sim_cell())  # the sim: a shared development machine


@pytest.mark.parametrize(('name', 'table', 'builder'), [('sim.launch.py', 'SIM_ARGUMENTS', 'sim_cell'),
                                                        ('robot.launch.py', 'ROBOT_ARGUMENTS', 'robot_cell')])
def test_launch_files_write_nothing_the_cell_description_holds(name, table, builder):
    """No executable, package-relative file or argument of ours is written in the launch file itself."""
    tree = ast.parse((LAUNCH / name).read_text())
    imports = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert ('sit_controller', 'cell') in imports
    attributes = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                  and isinstance(n.value, ast.Name) and n.value.id == 'cell'}
    assert {table, builder, 'PACKAGE_NAME'} <= attributes
    assert all(hasattr(cell, attribute) for attribute in attributes), attributes - set(dir(cell))
    literals = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    named = set(console_scripts()) | {a.name for a in getattr(cell, table)} | {'spawner', 'franka_bringup'}
    assert not literals & named, literals & named
    assert not any(text.endswith(('.yaml', '.launch.py')) for text in literals)


def test_setup_py_installs_every_launch_file():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    assert "('share/' + PACKAGE_NAME + '/launch', _files('launch', '*.launch.py'))" in ast.unparse(tree)
    assert {p.name for p in LAUNCH.glob('*.launch.py')} == {'sim.launch.py', 'robot.launch.py'}
