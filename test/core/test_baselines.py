"""Baselines: the textbook torques on the law's own path, integral action, the shared limits, the
SitController interface, task-space errors, and pd on case a in the plant."""
import numpy as np
import pinocchio
import pytest

from sit_controller.core.baselines import (
    FRANKA_IMPEDANCE_D_NM_S_RAD,
    FRANKA_IMPEDANCE_K_NM_RAD,
    INTEGRAL_CORNER_1_S,
    ComputedTorqueBaseline,
    JointImpedanceBaseline,
    OperationalSpaceBaseline,
)
from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.scenario import load_scenario
from sit_controller.models import FR3_MJCF_PATH, HOME_Q
from sit_controller.paths import config_dir

RNG = np.random.default_rng(5)
JOINT = {'reference.type': 'hold'}
TASK = {'task.space': 'task', 'reference.check_horizon_s': 1.0}


def small_state():
    return HOME_Q + RNG.uniform(-0.02, 0.02, 7), RNG.uniform(-0.05, 0.05, 7)


def nominal_model():
    model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
    return model, model.createData()


def coriolis_nm(q, dq):
    model, data = nominal_model()
    return pinocchio.nonLinearEffects(model, data, q, dq) - pinocchio.computeGeneralizedGravity(model, data, q)


def mass_matrix(q):
    model, data = nominal_model()
    mass = pinocchio.crba(model, data, q)
    return np.triu(mass) + np.triu(mass, 1).T


def test_pd_torque_is_franka_joint_impedance_with_coriolis_feed_forward():
    pd = JointImpedanceBaseline(ControllerConfig.from_parameters(JOINT))
    pd.arm(0.0, HOME_Q, np.zeros(7))
    q, dq = small_state()
    pd.step(0.001, q, dq)
    k, d = np.array(FRANKA_IMPEDANCE_K_NM_RAD), np.array(FRANKA_IMPEDANCE_D_NM_S_RAD)
    np.testing.assert_allclose(pd.tau, k * (HOME_Q - q) - d * dq + coriolis_nm(q, dq), atol=1e-9)
    np.testing.assert_allclose(pd.e, q - HOME_Q)


def test_a_rate_limited_pd_command_integrates_nothing():
    pd = JointImpedanceBaseline(ControllerConfig.from_parameters(JOINT))
    pd.arm(0.0, HOME_Q, np.zeros(7))
    pd.step(0.001, *small_state())
    assert pd.limiter.rate_limited_any and not pd.tau_integral.any()


def test_ctc_is_mass_matrix_times_pd_plus_coriolis_without_gravity_plus_integral_action():
    ctc = ComputedTorqueBaseline(ControllerConfig.from_parameters(JOINT))
    ctc.arm(0.0, HOME_Q, np.zeros(7))
    q, dq = small_state()
    ctc.step(0.001, q, dq)
    expected = mass_matrix(q) @ (256.0 * (HOME_Q - q) - 32.0 * dq) + coriolis_nm(q, dq)
    np.testing.assert_allclose(ctc.tau, expected, atol=1e-9)
    np.testing.assert_allclose(ctc.integral_gain_nm_rad_s, INTEGRAL_CORNER_1_S * 256.0 * np.diag(mass_matrix(HOME_Q)))


@pytest.mark.parametrize('baseline', [JointImpedanceBaseline, ComputedTorqueBaseline])
def test_joint_baselines_track_the_laws_tbg_path_from_the_measured_state(baseline):
    """x_d = x_r + h1 e(0) + h2 e_dot(0): at the measured state at arming, x_r from T on."""
    config = ControllerConfig.from_parameters({**JOINT, 'reference.start_rad': HOME_Q.tolist(), 'tbg.T_s': [2.0]})
    controller = baseline(config)
    q0, dq0 = HOME_Q + 0.3, np.full(7, 0.1)
    controller.arm(0.0, q0, dq0)
    path = controller.joint_reference
    path.evaluate(0.0)
    np.testing.assert_allclose(path.x, q0)
    np.testing.assert_allclose(path.x_dot, dq0)
    for t_s in (0.7, 1.3):
        path.evaluate(t_s - 1e-6)
        x_before, v_before = path.x.copy(), path.x_dot.copy()
        path.evaluate(t_s + 1e-6)
        x_after, v_after = path.x.copy(), path.x_dot.copy()
        path.evaluate(t_s)
        np.testing.assert_allclose(path.x_dot, (x_after - x_before) / 2e-6, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(path.x_ddot, (v_after - v_before) / 2e-6, rtol=1e-5, atol=1e-6)
        assert np.all(np.abs(path.x - HOME_Q) < 0.3 + 0.1 * t_s)        # between start and reference
    for t_s in (2.0, 3.0):
        path.evaluate(t_s)
        np.testing.assert_allclose(path.x, HOME_Q, atol=1e-12)
        np.testing.assert_allclose(path.x_dot, 0.0, atol=1e-12)


def test_task_space_ik_path_starts_at_the_measured_state():
    ctc = ComputedTorqueBaseline(ControllerConfig.from_parameters(TASK))
    q0 = HOME_Q + np.array([0.05, -0.05, 0.05, 0.05, -0.05, 0.05, 0.05])
    ctc.arm(0.0, q0, np.zeros(7))
    np.testing.assert_allclose(ctc.joint_reference.x, q0, atol=1e-8)


def _pd_held_off_by(offset_rad: float, ticks: int) -> JointImpedanceBaseline:
    """Franka's pd armed at HOME_Q, then held `offset_rad` off it on every joint for `ticks` ticks."""
    pd = JointImpedanceBaseline(ControllerConfig.from_parameters(JOINT))
    pd.arm(0.0, HOME_Q, np.zeros(7))
    for k in range(1, ticks + 1):
        pd.step(0.001 * k, HOME_Q + offset_rad, np.zeros(7))
    return pd


def test_integral_action_integrates_the_error_at_its_corner_frequency():
    pd = _pd_held_off_by(1e-3, 200)
    gain = INTEGRAL_CORNER_1_S * np.array(FRANKA_IMPEDANCE_K_NM_RAD)
    np.testing.assert_allclose(pd.tau_integral, -0.2 * gain * 1e-3, rtol=1e-9)   # 200 ticks of 1 mrad


def test_integral_action_is_clamped_at_its_bound():
    pd = _pd_held_off_by(1e-3, 20000)
    np.testing.assert_allclose(pd.tau_integral, -pd.integral_max_nm)           # clamped, not wound up


def test_integral_action_is_held_while_the_command_is_saturated():
    pd = _pd_held_off_by(1e-3, 200)
    held = pd.tau_integral.copy()
    for k in range(201, 301):                                                     # 0.5 rad: saturated
        pd.step(0.001 * k, HOME_Q - 0.5, np.zeros(7))
    assert pd.limiter.saturated_any
    np.testing.assert_array_equal(pd.tau_integral, held)


def test_pd_on_case_a_settles_by_T_within_every_limit():
    """Handed the law's path (not a 30 degree step), Franka's pd settles by T in the plant, within
    every limit, unsaturated (it went into a rate-limited limit cycle at 45 rad/s when stepped)."""
    scenario = load_scenario(config_dir() / 'experiments' / 'joint_space.yaml')
    recording, wall_time_s = run_in_process(scenario, 'pd')
    summary = summarize(recording, scenario=scenario.name, controller='pd', tolerance=scenario.tolerance,
                        wall_time_s=wall_time_s)
    assert summary['max_pos_violation_rad'] == 0.0 and summary['max_vel_violation_rad_s'] == 0.0
    assert summary['max_torque_ratio'] < 0.5 and summary['saturation_fraction_after_T'] == 0.0
    assert summary['settle_time_s'] is not None and summary['settle_time_s'] <= summary['T_s']
    assert summary['max_err_after_T'] < 0.005


def test_limits_are_the_shared_input_limiter():
    pd = JointImpedanceBaseline(ControllerConfig.from_parameters(JOINT))
    pd.arm(0.0, HOME_Q, np.zeros(7))
    u = pd.step(0.001, HOME_Q + 0.5, np.zeros(7))
    assert np.all(np.abs(u) <= 1.0 + 1e-12)              # 1000 Nm/s over 1 ms from zero
    for k in range(2, 400):
        u = pd.step(0.001 * k, HOME_Q + 0.5, np.zeros(7))
    assert np.all(np.abs(u) <= pd.limiter.tau_max_nm) and pd.limiter.saturated.all()


def test_osc_needs_a_task_stack():
    with pytest.raises(ConfigError, match='task.space'):
        OperationalSpaceBaseline(ControllerConfig.from_parameters(JOINT))


@pytest.mark.parametrize('baseline', [JointImpedanceBaseline, ComputedTorqueBaseline, OperationalSpaceBaseline])
def test_task_space_baselines_report_errors_in_task_coordinates(baseline):
    controller = baseline(ControllerConfig.from_parameters(TASK))
    controller.arm(0.0, HOME_Q, np.zeros(7))
    q, dq = small_state()
    u = controller.step(0.001, q, dq)
    controller.task.evaluate(q, dq)
    np.testing.assert_allclose(controller.e, controller.task.x - controller.reference.x)
    assert controller.e.shape == (7,) and np.all(np.isfinite(u)) and u is controller.u
    for name in ('t_armed_s', 'tau', 'e_dot', 'limiter', 'armed'):
        assert hasattr(controller, name)


def test_ik_joint_reference_realises_the_blended_task_path():
    ctc = ComputedTorqueBaseline(ControllerConfig.from_parameters(
        {**TASK, 'reference.position.type': 'hypotrochoid', 'reference.position.period_s': 4.0}))
    ctc.arm(0.0, HOME_Q, np.zeros(7))
    path = ctc.joint_reference
    for k in range(1, 1001):
        path.advance(0.001 * k)
    path.task.evaluate(path.x, path.x_dot)
    ctc.desired.evaluate(1.0)
    np.testing.assert_allclose(path.task.x, ctc.desired.x, atol=1e-5)
    np.testing.assert_allclose(path.task.x_dot, ctc.desired.x_dot, atol=1e-4)
