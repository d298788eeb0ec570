"""The disturbance estimate d_hat of the SIT law: the integral of the law's torque direction, projected onto
its bound, held while the command is limited or the barrier breached, cleared when turned off and at arming;
and the Coulomb friction feed-forward at the desired joint rate."""
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import estimate_rate_max, heaviest_mode_inertia
from sit_controller.core.law import SitController
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.warmup import CONFIG_DIR
from sit_controller.models import HOME_Q, TAU_MAX_NM

from strategies import LOOP_CHECKS_ONLY

SHIPPED = read_node_parameters(CONFIG_DIR / 'controller_joint_space.yaml')
HOLD = {'reference.type': 'hold', 'tbg.T_s': [2.0],
        **{name: SHIPPED[name] for name in ('gains.rho', 'gains.omega', 'gains.K', 'gains.joint_scale')}}
ESTIMATE_RATE = SHIPPED['disturbance_estimate.rate']    # 1/s: the shipped rate, inside estimate_rate_max at HOLD
C0 = 4.0 * HOLD['gains.rho'] / HOLD['gains.omega']
G = np.array(HOLD['gains.joint_scale'])


def armed(**changes):
    ctrl = SitController(ControllerConfig.from_parameters({**HOLD, **changes}))
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    return ctrl


def hold_offset(ctrl, offset_rad, ticks, t0_s=0.0):
    """Step the controller `ticks` times at HOME_Q + offset (still): a constant error after arming."""
    for k in range(1, ticks + 1):
        ctrl.step(t0_s + 0.001 * k, HOME_Q + offset_rad, np.zeros(7))


def test_estimate_integrates_the_torque_direction_at_rate_times_nominal_gain():
    """A constant error eps with eps_dot = 0: zeta = K eps, d_hat_i = -t omega_d (4 rho / omega) G_i K eps_i."""
    rate, ticks = ESTIMATE_RATE, 100
    ctrl = armed(**{'disturbance_estimate.rate': rate, 'tbg.T_s': [0.01]})
    offset = np.full(7, 1e-4)
    hold_offset(ctrl, offset, ticks, t0_s=0.02)        # after T: r = 0, eps = e
    c0 = C0
    integrated_s = 0.021 + (ticks - 1) * 0.001                  # the first tick integrates the 21 ms since arming
    np.testing.assert_allclose(ctrl.disturbance_estimate, -integrated_s * rate * c0 * G * 25.0 * offset, rtol=1e-9)
    assert np.all(ctrl.tau < -c0 * G * 25.0 * offset * 0.99)    # d_hat adds to the restoring torque


def test_the_estimate_off_adds_nothing_to_the_law():
    on, off = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE}), armed()
    assert off.config.parameters['disturbance_estimate.rate'] == 0.0      # off unless a file turns it on
    offset = np.full(7, 2e-3)
    hold_offset(on, offset, 50)
    hold_offset(off, offset, 50)
    assert np.all(off.disturbance_estimate == 0.0)
    direction = G * off.zeta
    coefficient = off.tau[0] / -direction[0]
    np.testing.assert_allclose(off.tau, -coefficient * direction, rtol=1e-12)   # tau = -c G W zeta, nothing added
    assert np.all(np.abs(on.tau) > np.abs(off.tau))


def test_estimate_stays_inside_its_bound():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE, 'disturbance_estimate.max_nm': list(0.02 * TAU_MAX_NM)})
    hold_offset(ctrl, np.full(7, 3e-3), 400)
    np.testing.assert_allclose(np.abs(ctrl.disturbance_estimate), 0.02 * TAU_MAX_NM, rtol=1e-12)


def test_estimate_bound_defaults_to_the_rated_payloads_gravity_plus_the_model_friction():
    """An empty disturbance_estimate.max_nm sizes d_max from the rated payload: its gravity torque at the flange,
    recomputed here with a frame Jacobian (J^T m g, MuJoCo's plant-side model, not the law's Pinocchio one) at
    the same postures, plus the model file's frictionloss."""
    import mujoco

    from sim_bridge.model import build_model
    from sit_controller.models import FLANGE_SITE_NAME, RATED_PAYLOAD_KG
    from sit_controller.models.rated_payload import postures
    model = build_model()
    data = mujoco.MjData(model)
    site = model.site(FLANGE_SITE_NAME).id
    jacobian = np.zeros((3, model.nv))
    largest = np.zeros(7)
    for q in postures():
        data.qpos[:7] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacobian, None, site)
        largest = np.maximum(largest, np.abs(jacobian[:, :7].T @ np.array([0.0, 0.0, -RATED_PAYLOAD_KG * 9.81])))
    expected = largest + model.dof_frictionloss[:7]
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    np.testing.assert_allclose(ctrl.params['estimate_max'][0], expected, rtol=2e-3)
    assert expected[1] > 0.25 * TAU_MAX_NM[1]      # joint 2 needs more than the old 0.25 tau_max


def test_estimate_is_held_while_the_barrier_is_breached():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    hold_offset(ctrl, np.full(7, 1e-3), 20)
    before = ctrl.disturbance_estimate.copy()
    assert np.all(before != 0.0)
    ctrl.step(0.021, HOME_Q + 0.05, np.zeros(7))               # |zeta| = 25 * 0.05 * sqrt(7) >> omega
    assert ctrl.in_breach
    np.testing.assert_array_equal(ctrl.disturbance_estimate, before)


def test_estimate_is_held_on_a_joint_whose_command_was_rate_limited():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    offset = np.zeros(7)
    offset[0] = 0.015                          # zeta_1 = 0.375 < omega: no breach, tau_1 ~ 13 Nm: rate-limited
    ctrl.step(0.001, HOME_Q + offset, np.zeros(7))
    assert ctrl.limiter.rate_limited[0] and not ctrl.in_breach
    held = ctrl.disturbance_estimate[0]
    ctrl.step(0.002, HOME_Q + offset, np.zeros(7))
    assert ctrl.disturbance_estimate[0] == held


def test_rearming_clears_the_estimate():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    hold_offset(ctrl, np.full(7, 1e-3), 50)
    assert np.all(ctrl.disturbance_estimate != 0.0)
    ctrl.arm(1.0, HOME_Q, np.zeros(7))
    assert np.all(ctrl.disturbance_estimate == 0.0)


def test_a_live_estimate_bound_projects_the_estimate_at_once():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    hold_offset(ctrl, np.full(7, 1e-3), 50)
    bound_nm = 0.001 * TAU_MAX_NM
    assert np.any(np.abs(ctrl.disturbance_estimate) > bound_nm)
    ctrl.apply_parameters({'disturbance_estimate.max_nm': list(bound_nm)})
    assert np.all(np.abs(ctrl.disturbance_estimate) <= bound_nm)


def test_turning_the_estimate_off_clears_it():
    ctrl = armed(**{'disturbance_estimate.rate': ESTIMATE_RATE})
    hold_offset(ctrl, np.full(7, 1e-3), 50)
    assert np.all(ctrl.disturbance_estimate != 0.0)
    ctrl.apply_parameters({'disturbance_estimate.rate': 0.0})
    assert np.all(ctrl.disturbance_estimate == 0.0)


@pytest.mark.parametrize('name, value', [('disturbance_estimate.rate', -1.0), ('disturbance_estimate.rate', 25.0),
                                         ('disturbance_estimate.max_nm', [-1.0] * 7),
                                         ('disturbance_estimate.max_nm', [1.0] * 6),
                                         ('friction.coulomb_nm', [-0.1] * 7)])
def test_values_outside_the_ranges_are_refused_naming_the_field(name, value):
    with pytest.raises(ConfigError, match=name.replace('.', r'\.')):
        ControllerConfig.from_parameters({name: value})
    ctrl = armed()
    with pytest.raises(ConfigError):
        ctrl.apply_parameters({name: value})


def test_friction_feed_forward_reaches_the_sign_of_the_desired_rate_at_its_own_rate():
    """A joint quintic: while the reference moves, tau carries f_c tanh(dq_d / 0.003) in its direction, reached
    from zero at f_c / t_f a second (t_f = FEEDFORWARD_TRANSITION_S), never faster."""
    coulomb = np.array([1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4])
    goal = HOME_Q + np.array([0.2, -0.2, 0.2, -0.2, 0.2, -0.2, 0.2])
    params = {'reference.type': 'quintic', 'reference.start_rad': list(HOME_Q), 'reference.goal_rad': list(goal),
              'reference.duration_s': 2.0}
    with_ff, without = armed(**params, **{'friction.coulomb_nm': list(coulomb)}), armed(**params)
    q_path = HOME_Q + 0.5 * (goal - HOME_Q)                        # on the path at mid-motion: dq_d is large
    step_nm = coulomb / FEEDFORWARD_TRANSITION_S * 0.001
    ramp_ticks = round(FEEDFORWARD_TRANSITION_S / 0.001)
    previous = np.zeros(7)
    for k in range(2 * ramp_ticks):
        for ctrl in (with_ff, without):
            ctrl.step(0.96 + 0.001 * k, q_path, np.zeros(7))
        feedforward = with_ff.tau - without.tau
        assert np.all(np.abs(feedforward - previous) <= step_nm * (1 + 1e-9)), k
        if k < ramp_ticks - 1:                                     # still on its ramp
            np.testing.assert_allclose(np.abs(feedforward), (k + 1) * step_nm, rtol=1e-6)
        previous = feedforward
    np.testing.assert_allclose(feedforward, coulomb * np.sign(goal - HOME_Q), rtol=1e-6)


def test_first_torque_is_zero_with_friction_on_whatever_the_arm_does_at_arming():
    """dq_d = W x_r_dot: zero at the start of a quintic, so tau(0) = 0 (zeta(0) = 0, d_hat(0) = 0) even when
    the arm moves at arming."""
    ctrl = SitController(ControllerConfig.from_parameters({
        **HOLD, 'reference.type': 'quintic', 'reference.goal_rad': list(HOME_Q + 0.1), 'reference.duration_s': 2.0,
        'disturbance_estimate.rate': ESTIMATE_RATE,
        'friction.coulomb_nm': [1.0, 1.0, 1.0, 1.0, 0.5, 0.4, 0.2]}))
    q, dq = HOME_Q + 0.05, np.full(7, 0.3)
    ctrl.arm(0.0, q, dq)
    np.testing.assert_allclose(ctrl.step(0.0, q, dq), 0.0, atol=1e-12)


def heaviest_mode_roots(params, rate):
    """Roots of m s^3 + c_0 (s + K)(s + omega_d) (the law near zeta = 0 with the estimate in continuous time, no
    delay, no lag, on the heaviest mode m under the rated payload, c_0 = 4 rho / omega)."""
    m = heaviest_mode_inertia(tuple(params['gains.joint_scale']))
    c0, k = 4.0 * params['gains.rho'] / params['gains.omega'], max(params['gains.K'])
    return np.roots([m, c0, c0 * (k + rate), c0 * k * rate])


@pytest.mark.parametrize('changes', [{}, {'gains.K': [10.0] * 7}, {'limits.worst_case_delay_ticks': 0}])
def test_the_continuous_cubic_would_accept_rates_the_discrete_bound_refuses(changes):
    """The sampled loop's delay and lags take margin the continuous Routh condition does not see: just above
    estimate_rate_max the cubic is still stable, and the rate is refused naming it and the bound."""
    base = {**HOLD, **LOOP_CHECKS_ONLY, **changes}
    params = ControllerConfig.from_parameters(base).parameters
    rate_max = estimate_rate_max(params)
    assert np.all(heaviest_mode_roots(params, 1.01 * rate_max).real < 0.0)
    ControllerConfig.from_parameters({**base, 'disturbance_estimate.rate': 0.99 * rate_max})
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**base, 'disturbance_estimate.rate': 1.01 * rate_max})
    assert "parameter 'disturbance_estimate.rate'" in str(refused.value) and '\n' not in str(refused.value)
    assert f'{rate_max:.4g}' in str(refused.value)


def test_the_heaviest_mode_is_at_least_the_arm_blocks_heaviest_with_the_payload():
    """m_G = max_q lambda_max(G^-1/2 M G^-1/2) with G = 1: at least the joint 1-4 block's largest eigenvalue
    over the rated payload's postures."""
    from sit_controller.core.gain_bounds import rated_payload_inertias
    block = np.max(np.linalg.eigvalsh(rated_payload_inertias()[:, :4, :4]))
    assert block <= heaviest_mode_inertia((1.0,) * 7)


def test_a_smaller_joint_scale_makes_the_heaviest_mode_heavier():
    """A joint's inertia counts 1 / G_i times in m_G: the shipped G (smaller at the wrist) and a wrist G of
    0.01 give heavier modes than G = 1."""
    assert heaviest_mode_inertia((1.0,) * 7) < heaviest_mode_inertia(tuple(G))
    assert heaviest_mode_inertia((1.0,) * 4 + (0.01,) * 3) > 2.0 * heaviest_mode_inertia((1.0,) * 7)
