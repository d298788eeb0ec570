"""The rated payload in process: 3 kg at the flange (T = 4 s, and T = 2 s from offsets of mixed sign) and a
2 kg suspended load are rejected by the disturbance estimate; with it off, the law is back to the old error."""
import dataclasses

import pytest

from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.scenario import load_scenario
from sit_controller.models import JOINT_NAMES
from sit_controller.paths import config_dir

SCENARIOS = config_dir() / 'experiments'
ESTIMATE_OFF = {'disturbance_estimate.rate': 0.0, 'friction.coulomb_nm': [0.0] * len(JOINT_NAMES)}


def run(name: str, controller: str = 'sit', **parameters):
    scenario = load_scenario(SCENARIOS / f'{name}.yaml')
    if parameters:
        scenario = dataclasses.replace(scenario, controller_parameters={**scenario.controller_parameters,
                                                                        **parameters})
    recording, wall_s = run_in_process(scenario, controller)
    return summarize(recording, scenario=scenario.name, controller=controller, tolerance=scenario.tolerance,
                     wall_time_s=wall_s)


@pytest.mark.parametrize('name', ['joint_space_payload_3kg', 'joint_space_payload_3kg_T2'])
def test_only_the_estimate_rejects_the_rated_payload(name):
    summary = run(name)
    assert summary['final_err'] <= 0.002
    assert summary['max_err_after_T'] < summary['tolerance']
    assert summary['max_pos_violation_rad'] == 0.0 and summary['saturation_fraction_after_T'] == 0.0
    off = run(name, **ESTIMATE_OFF)
    assert off['final_err'] > summary['tolerance']           # the stiffness alone leaves the payload's sag


def test_only_the_estimate_rejects_the_suspended_2kg_load():
    summary = run('task_space_suspended_2kg')
    assert summary['max_pos_err_after_T_m'] <= 0.003
    assert summary['max_pos_violation_rad'] == 0.0
    assert run('task_space_suspended_2kg', **ESTIMATE_OFF)['max_pos_err_after_T_m'] > 0.003


def test_undisturbed_case_a_after_T_is_no_worse_than_the_impedance_baseline():
    """pd: Franka's joint impedance example with integral action and friction feed-forward."""
    sit, pd = run('joint_space'), run('joint_space', 'pd')
    assert sit['max_err_after_T'] <= pd['max_err_after_T']
    assert sit['rms_err_after_T'] <= pd['rms_err_after_T']
