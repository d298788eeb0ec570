"""Scenario files are validated like parameter files: one line naming file, key, value and what is
allowed; sit-experiment exits 2. Every file in config/experiments/ loads."""
import copy
import json

import numpy as np
import pytest
import yaml

from sim_bridge.model import arm_slices, build_model
from sim_bridge.params import BRIDGE_PARAMETERS
from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import node_parameters, read_yaml
from sit_controller.experiment import cli
from sit_controller.experiment.ros_runner import BRIDGE_NODE_NAME, bridge_parameters
from sit_controller.experiment.runner import applicable_controllers, build_plant
from sit_controller.experiment.scenario import load_scenario
from sit_controller.paths import config_dir

SCENARIOS = config_dir() / 'experiments'
JOINT = yaml.safe_load((SCENARIOS / 'joint_space.yaml').read_text())
TASK = yaml.safe_load((SCENARIOS / 'task_space.yaml').read_text())
PULSE = {'start_s': 5.0, 'duration_s': 0.3, 'force_n': [50.0, 0.0, -50.0]}


def write(tmp_path, base, section, key, value):
    document = copy.deepcopy(base)
    document['controller']['params_file'] = str(SCENARIOS.parent / document['controller']['params_file'][3:])
    document.setdefault(section, {})[key] = value
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


# (base, section, key, value, words the one-line message must contain)
BAD = [
    (JOINT, 'plant', 'payload_mass_kg', -2, ['plant.payload_mass_kg', '-2', '[0.0, 20.0]']),
    (JOINT, 'plant', 'q_noise_std_rad', -1e-4, ['plant.q_noise_std_rad', '-0.0001', '[0.0, 0.01]']),
    (JOINT, 'plant', 'dq_noise_std_rad_s', -5e-3, ['plant.dq_noise_std_rad_s', '-0.005', '[0.0, 1.0]']),
    (JOINT, 'plant', 'wrench_pulses', [{**PULSE, 'duration_s': -0.3}],
     ['plant.wrench_pulses[0].duration_s', '-0.3', '[0.001,']),
    (JOINT, 'plant', 'wrench_pulses', [{'start_s': 5.0, 'duration_s': 0.3, 'force': [50, 0, -50]}],
     ['plant.wrench_pulses[0].force', "did you mean 'force_n'?"]),
    (JOINT, 'plant', 'wrench_pulses', [{**PULSE, 'start_s': 9.0}], ['wrench_pulses[0].start_s', '[0.0, 8.0]']),
    (JOINT, 'plant', 'wrench_pulses', [{**PULSE, 'force_n': [50.0, 0.0]}], ['wrench_pulses[0].force_n', '3 numbers']),
    (JOINT, 'plant', 'wrench_pulses', [{'duration_s': 0.3}], ['wrench_pulses[0].start_s', 'None']),
    (JOINT, 'plant', 'suspended_load_mass_kg', -1.0, ['plant.suspended_load_mass_kg', '-1.0', '[0.001, 20.0]']),
    (JOINT, 'plant', 'cable_length_m', 0.3, ['plant.cable_length_m', 'only with suspended_load_mass_kg']),
    (JOINT, 'plant', 'payload_mass', 1.0, ['plant.payload_mass', "did you mean 'payload_mass_kg'?"]),
    (JOINT, 'plant', 'gravity_compensation', 'yes', ['plant.gravity_compensation', 'true or false']),
    (JOINT, 'plant', 'friction_residual_fraction', 1.5, ['plant.friction_residual_fraction', '1.5', '[0.0, 1.0]']),
    (JOINT, 'plant', 'payload_attach_time_s', 9.0, ['plant.payload_attach_time_s', '[0, 8.0]']),
    (JOINT, 'plant', 'command_delay_ticks', 4, ['plant.command_delay_ticks', '4', 'an integer in [0, 3]']),
    (JOINT, 'plant', 'command_delay_ticks', 1.0, ['plant.command_delay_ticks', '1.0', 'an integer in [0, 3]']),
    (JOINT, 'scenario', 'seed', 1.5, ['scenario.seed', '1.5', 'an integer']),
    (JOINT, 'scenario', 'durations', 8.0, ['scenario.durations', "did you mean 'duration_s'?"]),
    (JOINT, 'scenario', 'tolerance', -0.01, ['scenario.tolerance', '-0.01']),
    (TASK, 'scenario', 'tolerance', {'position_m': 0.002, 'posture': 0.002},
     ['scenario.tolerance', 'every task of the stack (position_m, posture, joints_rad)']),
    (TASK, 'scenario', 'tolerance', {'position': 0.002, 'posture': 0.002, 'joints_rad': 0.002},
     ['scenario.tolerance.position', "did you mean 'position_m'?"]),
    (TASK, 'scenario', 'initial_offset_deg', 30.0, ['scenario.initial_offset_deg', 'only in joint space']),
    (JOINT, 'controller', 'parameters', {'gains': {'rho': -1.0}}, ['controller.parameters: gains.rho', '-1.0']),
]


@pytest.mark.parametrize('base, section, key, value, words', BAD,
                         ids=[f'{case[1]}.{case[2]}={case[3]!r}'[:60] for case in BAD])
def test_a_bad_scenario_value_is_refused_in_one_line_naming_it(tmp_path, base, section, key, value, words):
    path = write(tmp_path, base, section, key, value)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    message = str(err.value)
    assert '\n' not in message and message.count(str(path)) == 1
    for word in words:
        assert word in message


@pytest.mark.parametrize('base, section, key, value', [case[:4] for case in BAD],
                         ids=[f'{case[1]}.{case[2]}={case[3]!r}'[:60] for case in BAD])
def test_sit_experiment_exits_2_printing_the_refusal(tmp_path, capsys, base, section, key, value):
    path = write(tmp_path, base, section, key, value)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert cli.main([str(path), '--out', str(tmp_path / 'out'), '--no-plots']) == 2
    assert capsys.readouterr().err.strip() == f'sit-experiment: {err.value}'


def test_valid_plant_settings_reach_the_plant_normalised(tmp_path):
    document = copy.deepcopy(JOINT)
    document['controller']['params_file'] = str(SCENARIOS.parent / 'controller_joint_space.yaml')
    document['plant'].update({'q_noise_std_rad': 2e-4, 'wrench_pulses': [{'start_s': 5, 'duration_s': 0.3,
                                                                          'force_n': [50, 0, -50]}]})
    path = tmp_path / 'ok.yaml'
    path.write_text(yaml.safe_dump(document))
    plant = load_scenario(path).plant
    assert plant['q_noise_std_rad'] == 2e-4
    assert plant['wrench_pulses'] == [{'start_s': 5.0, 'duration_s': 0.3, 'force_n': (50.0, 0.0, -50.0),
                                       'torque_nm': (0.0, 0.0, 0.0)}]


@pytest.mark.parametrize('fraction', [None, 0.0, 0.4])
def test_the_bridges_parameter_file_carries_the_in_process_plant_friction(tmp_path, fraction):
    """A scenario's friction_residual_fraction (default: the model's, 1) reaches the in-process plant and
    the bridge's parameter file alike, not the bridge's own default (the robot's 0): the same plant both ways."""
    document = copy.deepcopy(JOINT)
    document['controller']['params_file'] = str(SCENARIOS.parent / 'controller_joint_space.yaml')
    if fraction is not None:
        document['plant']['friction_residual_fraction'] = fraction
    path = tmp_path / 'friction.yaml'
    path.write_text(yaml.safe_dump(document))
    scenario = load_scenario(path)
    model = build_model()
    arm = arm_slices(model)[1]
    expected = 1.0 if fraction is None else fraction
    in_process = build_plant(scenario).model.dof_frictionloss[arm]
    np.testing.assert_allclose(in_process, expected * model.dof_frictionloss[arm])
    assert model.dof_frictionloss[arm].min() > 0.0
    bridge_file = bridge_parameters(scenario)[BRIDGE_NODE_NAME]['ros__parameters']
    assert bridge_file['friction_residual_fraction'] == expected
    bridge_default, = (spec.default for spec in BRIDGE_PARAMETERS if spec.name == 'friction_residual_fraction')
    assert bridge_default == 0.0                   # the robot's: what a bridge started by hand has


@pytest.mark.parametrize('path', sorted(SCENARIOS.glob('*.yaml')), ids=lambda p: p.stem)
def test_every_scenario_file_loads_with_its_applicable_controllers(path):
    scenario = load_scenario(path)
    task_space = scenario.controller_parameters.get('task.space') == 'task'
    assert applicable_controllers(scenario) == (['sit', 'pd', 'ctc', 'osc'] if task_space else ['sit', 'pd', 'ctc'])
    if task_space:
        assert isinstance(scenario.tolerance, dict)      # one tolerance per task, each in its unit


def test_sit_experiment_runs_a_scenario_whose_params_file_has_a_glob_section(tmp_path):
    params = read_yaml(SCENARIOS.parent / 'controller_joint_space.yaml')
    params['/**']['ros__parameters']['gains']['K'] = [22.0] * 7          # not the table's default K
    document = {'/**/sit_controller': params['/**'],
                '/other_node': {'ros__parameters': {'gains': {'rho': -1.0}}}}     # not this node's: ignored
    (tmp_path / 'params.yaml').write_text(yaml.safe_dump(document))
    scenario = copy.deepcopy(JOINT)
    scenario['scenario']['duration_s'] = 2.0
    scenario['controller']['params_file'] = 'params.yaml'
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(scenario))
    file_gains = ControllerConfig.from_parameters(node_parameters(params, 'sit_controller', 'joint space'))
    assert cli.main([str(path), '--out', str(tmp_path / 'out'), '--no-plots']) == 0
    summary = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert summary['eps_bound'] == pytest.approx(file_gains.theorem_error_bound())    # the file's K and omega ran
    assert file_gains.theorem_error_bound() != ControllerConfig.from_parameters().theorem_error_bound()
