"""Task maps: Jacobians and drift against finite differences for every task type and a mixed stack."""
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.task_space import build_task_stack
from sit_controller.core.tasks import FrameKinematics, FramePositionTask, JointSubsetTask, TaskStack, ZAxisUpPostureTask
from sit_controller.models import HOME_Q

RNG = np.random.default_rng(3)
KINEMATICS = FrameKinematics('flange')


def fill(task, q):
    """x, J of one task at q."""
    KINEMATICS.update(q)
    x, jac = np.zeros(task.size), np.zeros((task.size, 7))
    task.prepare(jac)                   # the constant part of J, once (as TaskStack does)
    task.fill(KINEMATICS, q, x, jac)
    return x, jac


def drift(task, q, dq):
    KINEMATICS.update(q)
    KINEMATICS.update_bias(q, dq)
    out = np.zeros(task.size)
    task.fill_drift(KINEMATICS, dq, out)
    return out


def finite_difference_jacobian(task, q, h=1e-6):
    columns = []
    for i in range(7):
        step = np.zeros(7)
        step[i] = h
        columns.append((fill(task, q + step)[0] - fill(task, q - step)[0]) / (2 * h))
    return np.array(columns).T


def finite_difference_drift(task, q, dq, h=1e-6):
    """d/dt (J(q) dq) along q_dot = dq at fixed dq."""
    return (fill(task, q + h * dq)[1] @ dq - fill(task, q - h * dq)[1] @ dq) / (2 * h)


TASKS_UNDER_TEST = [FramePositionTask(), ZAxisUpPostureTask(), JointSubsetTask((2, 6)),
                    JointSubsetTask((0, 1, 3, 4, 5))]


@pytest.mark.parametrize('task', TASKS_UNDER_TEST, ids=lambda t: f'{t.name}{t.size}')
@pytest.mark.parametrize('trial', range(3))
def test_task_jacobian_matches_finite_differences(task, trial):
    q = HOME_Q + RNG.uniform(-0.5, 0.5, 7)
    np.testing.assert_allclose(fill(task, q)[1], finite_difference_jacobian(task, q), atol=1e-8)


@pytest.mark.parametrize('task', TASKS_UNDER_TEST, ids=lambda t: f'{t.name}{t.size}')
@pytest.mark.parametrize('trial', range(3))
def test_task_drift_matches_finite_differences(task, trial):
    q = HOME_Q + RNG.uniform(-0.5, 0.5, 7)
    dq = RNG.uniform(-1.0, 1.0, 7)
    np.testing.assert_allclose(drift(task, q, dq), finite_difference_drift(task, q, dq), atol=1e-7)


def test_posture_is_last_row_of_rotation():
    q = HOME_Q + RNG.uniform(-0.5, 0.5, 7)
    x, _ = fill(ZAxisUpPostureTask(), q)
    np.testing.assert_allclose(x, KINEMATICS.rotation[2, :2])
    np.testing.assert_allclose(fill(ZAxisUpPostureTask(), HOME_Q)[0], 0.0, atol=1e-12)   # home: tool z vertical


def make_stack(**params):
    return build_task_stack(ControllerConfig.from_parameters({'task.space': 'task', **params}))


@pytest.mark.parametrize('params', [{}, {'task.stack': ['joints', 'position'], 'task.joint_subset': [3, 5, 6, 7]},
                                    {'task.stack': ['posture', 'joints'], 'task.joint_subset': [1, 2, 3, 4, 6]}])
def test_a_mixed_stack_evaluates_consistently_in_place(params):
    stack = make_stack(**params)
    assert stack.dim == 7 and sum(stack.task_sizes) == 7 and stack.is_identity is False
    buffers = (stack.x, stack.x_dot, stack.W)
    q = HOME_Q + RNG.uniform(-0.4, 0.4, 7)
    dq = RNG.uniform(-1.0, 1.0, 7)
    stack.evaluate(q, dq)
    jac = stack.J.copy()
    numeric = np.zeros((7, 7))
    for i in range(7):
        step = np.zeros(7)
        step[i] = 1e-6
        stack.evaluate(q + step, dq)
        plus = stack.x.copy()
        stack.evaluate(q - step, dq)
        numeric[:, i] = (plus - stack.x) / 2e-6
    np.testing.assert_allclose(jac, numeric, atol=1e-8)
    stack.evaluate(q, dq)
    np.testing.assert_allclose(stack.x_dot, jac @ dq, atol=1e-12)
    assert stack.sigma_min > stack.sigma_threshold and stack.damping == 0.0
    np.testing.assert_allclose(stack.W @ jac, np.eye(7), atol=1e-9)
    assert all(a is b for a, b in zip(buffers, (stack.x, stack.x_dot, stack.W), strict=True))    # filled in place


def test_damping_switches_on_near_a_singularity():
    stack = make_stack(**{'task.damping_max': 0.1, 'task.sigma_threshold': 0.05})
    q = HOME_Q.copy()
    q[3] = -0.16              # elbow almost straight: the position task loses a direction
    q[1] = 0.0
    stack.evaluate(q, np.zeros(7))
    assert stack.sigma_min < 0.05 and 0.0 < stack.damping <= 0.1
    assert np.all(np.isfinite(stack.W))
    jjt = stack.J @ stack.J.T + stack.damping**2 * np.eye(7)
    np.testing.assert_allclose(stack.W, stack.J.T @ np.linalg.inv(jjt), atol=1e-8)


@pytest.mark.parametrize('params, field', [
    ({'task.stack': ['position', 'posture']}, 'task.stack'),
    ({'task.stack': ['position', 'position', 'joints'], 'task.joint_subset': [1]}, 'task.stack'),
    ({'task.joint_subset': [3, 3]}, 'task.joint_subset'),
    ({'task.joint_subset': [0, 7]}, 'task.joint_subset'),
    ({'task.stack': ['position', 'orientation', 'joints']}, 'task.stack'),
    ({'reference.joints.start_rad': [0.1, 0.2, 0.3]}, 'reference.joints.start_rad'),
])
def test_bad_stacks_name_the_field(params, field):
    with pytest.raises(ConfigError) as info:
        ControllerConfig.from_parameters({'task.space': 'task', **params})
    assert info.value.field == field


def test_unknown_frame_is_refused():
    with pytest.raises(ConfigError, match='task.frame'):
        make_stack(**{'task.frame': 'gripper_tip'})


def test_stack_of_wrong_total_size_is_refused_by_the_class():
    with pytest.raises(ValueError, match='sum to 5'):
        TaskStack([FramePositionTask(), ZAxisUpPostureTask()], KINEMATICS)
