"""Baselines: the textbook torques, the shared limits, the SitController interface, task-space errors."""
import numpy as np
import pinocchio
import pytest

from sit_controller.core.baselines import (
    FRANKA_IMPEDANCE_D_NM_S_RAD,
    FRANKA_IMPEDANCE_K_NM_RAD,
    ComputedTorqueBaseline,
    JointImpedanceBaseline,
    OperationalSpaceBaseline,
)
from sit_controller.core.config import ConfigError, ControllerConfig
from sit_controller.models import FR3_MJCF_PATH, HOME_Q

RNG = np.random.default_rng(5)
JOINT = {'reference.type': 'hold'}
TASK = {'task.space': 'task', 'reference.check_horizon_s': 1.0}


def small_state():
    return HOME_Q + RNG.uniform(-0.02, 0.02, 7), RNG.uniform(-0.05, 0.05, 7)


def test_pd_is_franka_joint_impedance():
    pd = JointImpedanceBaseline(ControllerConfig.from_parameters(JOINT))
    pd.arm(0.0, HOME_Q, np.zeros(7))
    q, dq = small_state()
    pd.step(0.001, q, dq)
    np.testing.assert_allclose(pd.tau, np.array(FRANKA_IMPEDANCE_K_NM_RAD) * (HOME_Q - q)
                               - np.array(FRANKA_IMPEDANCE_D_NM_S_RAD) * dq)
    np.testing.assert_allclose(pd.e, q - HOME_Q)


def test_ctc_is_mass_matrix_times_pd_plus_coriolis_without_gravity():
    ctc = ComputedTorqueBaseline(ControllerConfig.from_parameters(JOINT))
    ctc.arm(0.0, HOME_Q, np.zeros(7))
    q, dq = small_state()
    ctc.step(0.001, q, dq)
    model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
    data = model.createData()
    mass = pinocchio.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    coriolis = pinocchio.nonLinearEffects(model, data, q, dq) - pinocchio.computeGeneralizedGravity(model, data, q)
    expected = mass @ (256.0 * (HOME_Q - q) - 32.0 * dq) + coriolis
    np.testing.assert_allclose(ctc.tau, expected, atol=1e-9)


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


def test_ik_joint_reference_realises_the_task_reference():
    ctc = ComputedTorqueBaseline(ControllerConfig.from_parameters(
        {**TASK, 'reference.position.type': 'hypotrochoid', 'reference.position.period_s': 4.0}))
    ctc.arm(0.0, HOME_Q, np.zeros(7))
    path = ctc.joint_reference
    for k in range(1, 1001):
        path.advance(0.001 * k)
    path.task.evaluate(path.x, path.x_dot)
    ctc.reference.evaluate(1.0)
    np.testing.assert_allclose(path.task.x, ctc.reference.x, atol=1e-5)
    np.testing.assert_allclose(path.task.x_dot, ctc.reference.x_dot, atol=1e-4)
