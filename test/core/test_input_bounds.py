"""core.input_bounds: the largest torque the law can ask inside its barrier, the estimate's range sized from the
rated payload, and the refusal of a set whose barrier term alone would saturate a joint before any breach."""
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import check_admissible_gains
from sit_controller.core.input_bounds import (
    INPUT_MARGIN_FRACTION,
    barrier_authority_nm,
    barrier_error_max_rad,
    breach_damping_nm_s,
    disturbance_max_nm,
    largest_input_nm,
)
from sit_controller.core.law import SitController
from sit_controller.core.law_tick import braking_surface
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import coerced_parameters
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.warmup import CONFIG_DIR
from sit_controller.experiment.scenario import scenario_from_document
from sit_controller.models import HOME_Q

SHIPPED_JOINT = read_node_parameters(CONFIG_DIR / 'controller_joint_space.yaml')
ISSUE_CASE = {'gains.omega': 2.0, 'gains.rho': 24.0}       # c_lo = 4 rho / omega = 48 Nm s/rad, thrown by a push
# omega 2 with the shipped c_lo = 4 rho / omega, which the sampled loop admits: only the input check refuses it
WIDE_BARRIER = {'gains.omega': 2.0, 'gains.rho': 2.0 / SHIPPED_JOINT['gains.omega'] * SHIPPED_JOINT['gains.rho']}


def test_the_issues_wide_barrier_is_refused_in_one_line_naming_a_gain():
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**SHIPPED_JOINT, **ISSUE_CASE})
    message = str(refused.value)
    assert '\n' not in message and ("'gains.rho'" in message or "'gains.omega'" in message)


def test_shipped_joint_space_file_leaves_every_joint_its_margin():
    p = ControllerConfig.from_parameters(SHIPPED_JOINT).parameters
    assert np.all(largest_input_nm(p) <= (1.0 - INPUT_MARGIN_FRACTION) * p['limits.tau_max_nm'])


def test_a_wide_barrier_at_the_shipped_damping_is_refused_in_one_line_naming_omega():
    loop_only = {**SHIPPED_JOINT, **WIDE_BARRIER}
    check_admissible_gains(coerced_parameters(loop_only))
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**SHIPPED_JOINT, **WIDE_BARRIER})
    message = str(refused.value)
    assert "'gains.omega'" in message and 'omega <= ' in message and 'on joint ' in message and '\n' not in message
    bound = float(message.split('omega <= ')[1].split()[0])
    ratio = WIDE_BARRIER['gains.rho'] / WIDE_BARRIER['gains.omega']
    ControllerConfig.from_parameters({**SHIPPED_JOINT, 'gains.omega': 0.99 * bound, 'gains.rho': 0.99 * bound * ratio})
    with pytest.raises(ConfigError, match='gains.omega'):
        ControllerConfig.from_parameters({**SHIPPED_JOINT, 'gains.omega': 1.01 * bound,
                                          'gains.rho': 1.01 * bound * ratio})


def test_a_wide_barrier_is_refused_in_a_scenario_file_naming_the_override():
    document = {'scenario': {'name': 'wide', 'initial_offset_deg': 30.0},
                'controller': {'params_file': 'controller_joint_space.yaml', 'parameters': WIDE_BARRIER},
                'plant': {'command_delay_ticks': 2, 'wrench_pulses': [
                    {'start_s': 6.0, 'duration_s': 0.3, 'force_n': [0.0, 0.0, -150.0]}]}}
    with pytest.raises(ConfigError, match=r'controller\.parameters: gains\.omega'):
        scenario_from_document(document, CONFIG_DIR / 'wide.yaml')


def test_a_live_widening_of_the_barrier_is_refused_leaving_the_gains_unchanged():
    ctrl = SitController(ControllerConfig.from_parameters({**SHIPPED_JOINT, 'reference.type': 'hold'}))
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    with pytest.raises(ConfigError, match='gains.omega'):
        ctrl.apply_parameters(WIDE_BARRIER)
    assert ctrl.omega == SHIPPED_JOINT['gains.omega'] and ctrl.rho == SHIPPED_JOINT['gains.rho']


@pytest.mark.parametrize('joint', range(7))
def test_the_law_at_the_edge_of_its_barrier_asks_no_more_than_the_bound(joint):
    """The compiled law with all of zeta on one joint just inside the barrier (c at its cap c_max) and d_hat at its
    bound in the same direction asks |tau_i| within largest_input_nm[i] less the feed-forward (the reference holds:
    no feed-forward), and no less than 97 % of that: the bound is the law's own worst case."""
    p = {**SHIPPED_JOINT, 'reference.type': 'hold', 'tbg.T_s': [0.01], 'filter.cutoff_hz': 0.0}
    ctrl = SitController(ControllerConfig.from_parameters(p))
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    g = ctrl.config.gains
    offset = np.zeros(7)
    offset[joint] = 0.999 * (1.0 - g.min_margin_fraction) * g.omega / g.K[joint]    # zeta = K eps on one joint
    d_max = disturbance_max_nm(ctrl.config.parameters)
    ctrl.disturbance_estimate[joint] = -d_max[joint]            # the estimate pushing with the barrier term
    ctrl.limiter.saturated[joint] = True                       # held this tick: it stays at its bound
    ctrl.step(0.02, HOME_Q + offset, np.zeros(7))
    assert ctrl.gain_capped
    asked = abs(ctrl.tau[joint])
    bound = largest_input_nm(ctrl.config.parameters)[joint] - ctrl.config.parameters['friction.coulomb_nm'][joint]
    assert 0.97 * bound <= asked <= bound      # |zeta| = 0.999 (1 - f) omega of the bound's omega


def _refusal(changes) -> str:
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**SHIPPED_JOINT, **changes})
    message = str(refused.value)
    assert '\n' not in message
    return message


def test_a_barrier_that_cannot_hold_the_rated_disturbance_is_refused_naming_omega():
    p = coerced_parameters(SHIPPED_JOINT)
    held = barrier_authority_nm(p)
    weak = 0.9 * float(np.min(disturbance_max_nm(p)[1:4] / held[1:4])) * p['gains.omega']   # same rho / omega
    message = _refusal({'gains.omega': weak, 'gains.rho': weak / p['gains.omega'] * p['gains.rho'],
                        'gains.K': [50.0 * weak] * 7})
    assert "'gains.omega'" in message and 'omega >= ' in message


def test_an_error_bound_past_the_reference_margin_is_refused_naming_k():
    message = _refusal({'gains.K': [25.0, 12.0, 25.0, 25.0, 25.0, 25.0, 25.0]})
    assert "'gains.K[1]'" in message and 'constraints.reference_margin_rad' in message


def test_a_joint_damped_too_little_on_a_breach_is_refused_naming_its_scale():
    message = _refusal({'gains.joint_scale': [0.3, 1.0, 1.0, 1.0, 0.16, 0.18, 0.15], 'disturbance_estimate.rate': 0.0})
    assert "'gains.joint_scale[0]'" in message and 'G_i >= ' in message


def test_the_breach_damping_of_the_shipped_files_is_above_the_robots_reach_over_its_speed():
    for name in ('controller_joint_space.yaml', 'controller_task_space.yaml'):
        p = coerced_parameters(read_node_parameters(CONFIG_DIR / name))
        assert np.all(breach_damping_nm_s(p) >= p['limits.tau_max_nm'] / p['limits.dq_max_rad_s'])


def test_the_error_bound_inside_the_barrier_is_what_the_surface_lets_eps_reach():
    """eps' = -K phi(eps) + zeta with zeta held at omega from eps = 0 (the worst case inside the barrier) settles at
    barrier_error_max_rad, on the linear part and on the braking curve."""
    p = coerced_parameters(SHIPPED_JOINT)
    for braking in (np.full(7, 1e4), np.full(7, 3.0)):       # linear part only; the curve reached early
        q = {**p, 'gains.braking_rad_s2': braking}
        bound = barrier_error_max_rad(q)
        eps, dt = np.zeros(7), 1e-4
        for _ in range(20000):
            speed = np.array([braking_surface(e, k, a) for e, k, a in zip(eps, q['gains.K'], braking, strict=True)])
            eps += dt * (q['gains.omega'] - speed)
        np.testing.assert_allclose(eps, bound, rtol=1e-3)
        assert np.all(eps < bound)
