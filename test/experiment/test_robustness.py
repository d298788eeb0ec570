"""Issue 12 in process: pushes, measurement noise, goals near the limits and any admissible gains keep
the arm inside its limits; after a push the error is back within tolerance within T."""
import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import read_yaml
from sit_controller.experiment.metrics import summarize, within_tolerance
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.scenario import load_scenario, scenario_from_document
from sit_controller.paths import config_dir

from strategies import valid_gains

SCENARIOS = config_dir() / 'experiments'
RECOVERY_MAX_S = 0.2      # after the last push, back within tolerance (the disturbance estimate's windup included)


def run(name: str, **changes):
    scenario = load_scenario(SCENARIOS / f'{name}.yaml')
    if changes:
        scenario = dataclasses.replace(scenario, **changes)
    return run_scenario(scenario)


def run_scenario(scenario):
    """(scenario, recording, summary) of an in-process run."""
    recording, wall_s = run_in_process(scenario)
    summary = summarize(recording, scenario=scenario.name, controller='sit', tolerance=scenario.tolerance,
                        wall_time_s=wall_s)
    return scenario, recording, summary


def assert_inside_limits(summary):
    assert summary['max_pos_violation_rad'] == 0.0
    assert summary['max_vel_violation_rad_s'] == 0.0
    assert summary['max_torque_ratio'] <= 1.0
    assert summary['max_torque_rate_nm_s'] <= 1000.0 + 1e-9


def assert_back_within_T_after_each_push(scenario, rec) -> int:
    """Every push ending after T is followed by the error back within tolerance (each task in its own)
    at most T after it ends and before the next; returns how many pushes were checked."""
    inside = within_tolerance(rec, scenario.tolerance)
    pulses = scenario.plant['wrench_pulses']
    ends = [p['start_s'] + p['duration_s'] for p in pulses]
    nexts = [p['start_s'] for p in pulses[1:]] + [scenario.duration_s]
    checked = 0
    for end_s, next_s in zip(ends, nexts, strict=True):
        if end_s < rec.horizon_s:
            continue                                     # a push in the transient: checked at the end
        window = (rec.t_s >= end_s) & (rec.t_s < next_s)
        above = np.flatnonzero(~inside[window])
        back_s = rec.t_s[window][above[-1] + 1] - end_s if above.size else 0.0
        assert above.size == 0 or above[-1] + 1 < window.sum(), f'not back before the push at {next_s} s'
        assert back_s <= min(rec.horizon_s, next_s - end_s)
        checked += 1
    return checked


@pytest.mark.parametrize('name', ['joint_space_push', 'task_space_push'])
def test_pushes_after_T_recover_within_T_before_the_next(name):
    """Each push ends with the error back within tolerance at most T after it ends (and before the next), the
    last within RECOVERY_MAX_S."""
    scenario, rec, summary = run(name)
    assert_inside_limits(summary)
    assert assert_back_within_T_after_each_push(scenario, rec) >= 3
    assert summary['replans'] >= 3                     # the gain bound acted on the pushes
    assert summary['recovered_within_s'] is not None and summary['recovered_within_s'] <= RECOVERY_MAX_S
    assert within_tolerance(rec, scenario.tolerance)[rec.t_s >= rec.t_s[-1] - 1.0].all()


def test_pushes_during_the_transient_recover_within_RECOVERY_MAX_S():
    _, _, summary = run('joint_space_push_transient')
    assert_inside_limits(summary)
    assert summary['recovered_within_s'] is not None and summary['recovered_within_s'] <= RECOVERY_MAX_S
    assert summary['final_err'] < summary['tolerance']


@pytest.mark.parametrize('name, clean', [('joint_space_noise', 'joint_space'), ('task_space_noise', 'task_space'),
                                         ('task_space_suspended_1kg_noise', 'task_space_suspended_1kg')])
def test_noise_barely_engages_the_limiters_keeping_the_error_bounded(name, clean):
    """q noise 2e-4 rad, dq noise 5e-3 rad/s (filter.cutoff_hz = 100): the torque and rate limits act on
    fewer than 5 % of the ticks after T, the error after T stays within 25 % of the noise-free run's plus
    the noise's own footprint in the error the law sees (3 sigma_q sqrt(7))."""
    scenario, _, summary = run(name)
    _, _, reference = run(clean)
    assert_inside_limits(summary)
    assert summary['saturation_fraction_after_T'] < 0.05
    assert summary['rate_limited_fraction_after_T'] < 0.05
    noise_footprint = 3.0 * scenario.plant['q_noise_std_rad'] * np.sqrt(7)
    assert summary['max_err_after_T'] <= 1.25 * reference['max_err_after_T'] + noise_footprint
    assert summary['max_err_after_T'] <= summary['eps_bound']


def test_a_pushed_payload_at_a_goal_near_the_limits_never_crosses_them():
    """Joints 1 and 6 at the reference margin (+1 mrad) from their limits, 3 kg, 60 N pushes toward them."""
    _, _, summary = run('joint_space_near_limit')
    assert_inside_limits(summary)
    assert summary['final_err'] < summary['tolerance']


def test_goal_5_mrad_inside_a_limit_is_refused_naming_the_margin():
    scenario = load_scenario(SCENARIOS / 'joint_space_near_limit.yaml')
    params = dict(scenario.controller_parameters)
    goal = list(params['reference.goal_rad'])
    goal[5] = ControllerConfig.from_parameters().limits.q_min_rad[5] + 0.005
    with pytest.raises(ConfigError, match='constraints.reference_margin_rad') as info:
        ControllerConfig.from_parameters({**params, 'reference.goal_rad': goal})
    assert info.value.field == 'reference.goal_rad[5]'


def test_a_pushed_payload_on_a_task_path_at_the_margin_never_crosses_the_limits():
    """Case b's curve moved until its IK joint path folds joint 4 to the reference margin (+1 mrad) of its
    limit, 3 kg, 60 N pushes toward the limit at the closest approaches: the pushes take joint 4 past the
    margin, never past the limit, and each time the error is back within tolerance within T."""
    scenario, rec, summary = run('task_space_near_limit')
    assert_inside_limits(summary)
    margin_rad = scenario.controller_config().parameters['constraints.reference_margin_rad']
    assert 0.0 < summary['min_pos_margin_rad'] < margin_rad       # the pushes used the margin, not more
    assert assert_back_within_T_after_each_push(scenario, rec) == 3
    assert within_tolerance(rec, scenario.tolerance)[rec.t_s >= rec.t_s[-1] - 1.0].all()


@pytest.mark.parametrize('centre_x_m', [0.2706, 0.2840])      # joint 4's IK path 5 and 29 mrad from its limit
def test_task_path_inside_the_margin_is_refused_at_arming_naming_the_margin(centre_x_m):
    document = read_yaml(SCENARIOS / 'task_space_near_limit.yaml')
    document['controller']['parameters']['reference']['position']['centre_m'][0] = centre_x_m
    scenario = scenario_from_document(document, SCENARIOS / 'task_space_near_limit.yaml')
    controller = SitController(scenario.controller_config())
    with pytest.raises(ConfigError, match='constraints.reference_margin_rad') as info:
        controller.arm(0.0, scenario.initial_q_rad, np.zeros(7))
    assert info.value.field == 'reference (joint 4)' and '\n' not in str(info.value)
    assert not controller.armed


OUTSIDE_THE_ADMISSIBLE_SET = [{'gains.omega': 1e-4}, {'gains.omega': 0.01}, {'gains.rho': 1e4},
                              {'gains.joint_scale': [1000.0] * 7}, {'gains.K': [400.0] * 7},
                              {'gains.beta': 5e4}, {'filter.cutoff_hz': 5.0}]


@pytest.mark.parametrize('changes', OUTSIDE_THE_ADMISSIBLE_SET)
def test_gains_outside_the_admissible_set_are_refused_at_start(changes):
    scenario = load_scenario(SCENARIOS / 'joint_space.yaml')
    name = next(iter(changes))
    with pytest.raises(ConfigError) as info:
        ControllerConfig.from_parameters({**scenario.controller_parameters, **changes})
    assert info.value.field.startswith('gains.rho' if name in ('gains.omega', 'gains.joint_scale') else name)
    assert 'allowed' in str(info.value) and '<=' in str(info.value) or '[' in str(info.value)


@pytest.mark.parametrize('changes', OUTSIDE_THE_ADMISSIBLE_SET)
def test_gains_outside_the_admissible_set_are_refused_live(changes):
    scenario = load_scenario(SCENARIOS / 'joint_space.yaml')
    controller = SitController(scenario.controller_config())
    with pytest.raises(ConfigError):
        controller.apply_parameters(changes)
    assert controller.config is not None and controller.omega == scenario.controller_config().gains.omega


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=valid_gains)
def test_any_admissible_gains_run_case_a_inside_the_limits(params):
    """Gains drawn from the admissible set (strategies.valid_gains), case a in the plant for 2 s."""
    scenario = load_scenario(SCENARIOS / 'joint_space.yaml')
    flat = {**scenario.controller_parameters, **{k: v for k, v in params.items() if k != 'tbg.T_s'}}
    scenario = dataclasses.replace(scenario, controller_parameters=flat, duration_s=2.0)
    recording, wall_s = run_in_process(scenario)
    summary = summarize(recording, scenario='a', controller='sit', tolerance=0.01, wall_time_s=wall_s)
    assert_inside_limits(summary)
