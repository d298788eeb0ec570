"""The corners of the admissible set (gain_bounds.check_admissible_gains) in process: K at its bound with rho at
its bound for the filter and joint scale at their worst, and the disturbance estimate's rate at its bound, under
the push set (70 / 100 / 150 N for 0.3 s, 40 N for 2 s, in the transient and after T, at the case a and case b
goals) with the declared worst-case
delay in the plant: no limit crossed, back within tolerance after each push, no divergence. The larger
grid is config/sweeps/case_a_push_delay.yaml (sit-sweep)."""
import dataclasses

import pytest
from test_robustness import assert_back_within_T_after_each_push, assert_inside_limits, run_scenario

from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import estimate_rate_max, sliding_gain_max
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS, coerced_parameters
from sit_controller.experiment.scenario import load_scenario
from sit_controller.paths import config_dir

from strategies import inside_the_input_limits

SCENARIOS = config_dir() / 'experiments'
WORST_DELAY_TICKS = SPECS['limits.worst_case_delay_ticks'].default
DIVERGED = 0.5   # error after T (rad, or m and 1 in task space) past which a run has diverged (they reach 3-5)


def k_at_its_bound(params) -> float:
    return sliding_gain_max(params.get('control_period_s', SPECS['control_period_s'].default),
                            SPECS['limits.tau_max_nm'].default, SPECS['limits.dtau_max_nm_s'].default,
                            params.get('limits.worst_case_delay_ticks', WORST_DELAY_TICKS),
                            params.get('friction.coulomb_nm', SPECS['friction.coulomb_nm'].default))


def rho_at_its_bound(params) -> float:
    """The largest rho accepted with the other parameters (read off the refusal of a rho far above it)."""
    try:
        ControllerConfig.from_parameters({**params, 'gains.rho': 1e4})
    except ConfigError as refused:
        return 0.999 * float(str(refused).split('rho <= ')[1].split()[0])
    raise AssertionError('rho = 1e4 accepted')


def estimate_rate_at_its_bound(params) -> float:
    without_estimate = {**params, 'disturbance_estimate.rate': 0.0}
    return 0.999 * estimate_rate_max(coerced_parameters(without_estimate))


def corner(scenario, **changes):
    """The scenario's gains with `changes`, then K, rho and the estimate's rate at their bounds (in that order:
    rho's bound depends on K, the rate's on both), each G_i in joint space at most the input check's bound."""
    params = {**scenario.controller_parameters, **changes}
    params['gains.K'] = [k_at_its_bound(params)] * 7
    for _ in range(4):      # joint space: G lowered to the input check's bound moves rho's and the rate's bounds
        scale = list(params['gains.joint_scale'])
        params['disturbance_estimate.rate'] = 1e-9      # c_max at its largest (the estimate's range counted)
        params['gains.rho'] = rho_at_its_bound(params)
        params = inside_the_input_limits(params, 0.99)
        params['disturbance_estimate.rate'] = estimate_rate_at_its_bound(params)
        if list(params['gains.joint_scale']) == scale:
            break
    return inside_the_input_limits(params, 0.99)     # with the rate at its bound


CORNERS = {   # the others at their worst: no filter gives the largest c_max, G = 1 the largest G / m
    'filter_shipped': {},
    'no_filter': {'filter.cutoff_hz': 0.0},
    'joint_scale_1': {'gains.joint_scale': [1.0] * 7},
}


# (scenario, corner, whether every push is checked back within tolerance before the next); G = 1 in task space is
# outside the accepted set (rho's sampled-data bound there, 2.4, leaves joint 1 less breach damping than
# tau_max / dq_max: docs/theory.md, disturbance authority)
CASES = [(name, corner_name, True) for name in ('joint_space_push', 'task_space_push') for corner_name in CORNERS
         if not (name == 'task_space_push' and corner_name == 'joint_scale_1')]


def test_g_1_in_task_space_is_outside_the_accepted_set():
    scenario = load_scenario(SCENARIOS / 'task_space_push.yaml')
    with pytest.raises(ConfigError, match=r"'gains.joint_scale\[0\]'.*on a breach the law damps"):
        ControllerConfig.from_parameters(corner(scenario, **CORNERS['joint_scale_1']))


@pytest.mark.parametrize('name, corner_name, back_before_the_next', CASES, ids=[f'{c[0]}-{c[1]}' for c in CASES])
def test_a_corner_of_the_admissible_set_survives_the_push_set_with_the_worst_case_delay(name, corner_name,
                                                                                       back_before_the_next):
    scenario = load_scenario(SCENARIOS / f'{name}.yaml')
    scenario = dataclasses.replace(scenario, controller_parameters=corner(scenario, **CORNERS[corner_name]),
                                   plant={**scenario.plant, 'command_delay_ticks': WORST_DELAY_TICKS})
    _, rec, summary = run_scenario(scenario)
    assert_inside_limits(summary)
    assert summary['max_err_after_T'] < DIVERGED
    if back_before_the_next:
        assert assert_back_within_T_after_each_push(scenario, rec) >= 2


@pytest.mark.parametrize('change, name', [({'gains.K': [1.01 * k_at_its_bound({})] * 7}, 'gains.K[0]'),
                                          ({'RHO': 1.01}, 'gains.rho'), ({'RATE': 1.01}, 'disturbance_estimate.rate')])
def test_just_outside_a_corner_is_refused_in_one_line_naming_the_parameter(change, name):
    scenario = load_scenario(SCENARIOS / 'joint_space_push.yaml')
    params = corner(scenario)
    if 'RHO' in change:
        params['gains.rho'] *= change['RHO'] / 0.999
    elif 'RATE' in change:
        params['disturbance_estimate.rate'] *= change['RATE'] / 0.999
    else:
        params.update(change)
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters(params)
    assert f"parameter '{name}'" in str(refused.value) and '\n' not in str(refused.value)
