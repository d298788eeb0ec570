"""References: derivatives, arming, and the Assumption-2 check that refuses what cannot be followed."""
import math

import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.references import HypotrochoidReference, QuinticReference, SineReference, StackedReference
from sit_controller.core.task_space import build_task_and_reference, check_task_reference
from sit_controller.models import HOME_Q


def assert_derivatives_consistent(reference, times, h=1e-5):
    for t in times:
        reference.evaluate(t + h)
        x_plus, v_plus = reference.x.copy(), reference.x_dot.copy()
        reference.evaluate(t - h)
        x_minus, v_minus = reference.x.copy(), reference.x_dot.copy()
        reference.evaluate(t)
        np.testing.assert_allclose(reference.x_dot, (x_plus - x_minus) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(reference.x_ddot, (v_plus - v_minus) / (2 * h), atol=1e-6)


def _armed_sine() -> SineReference:
    ref = SineReference(None, 0.01, 10.0, 2)
    ref.arm(np.array([0.3, -0.2]))
    return ref


def test_sine_is_x0_plus_a_sin_with_x0_measured_at_arming():
    ref = _armed_sine()
    ref.evaluate(2.5)
    np.testing.assert_allclose(ref.x, [0.31, -0.19])


def test_sine_derivatives_are_consistent():
    assert_derivatives_consistent(_armed_sine(), [0.0, 1.3, 7.9])


def test_sine_peak_speed_is_a_w():
    np.testing.assert_allclose(_armed_sine().peak_speed(), 0.01 * 2 * math.pi / 10.0)


@pytest.mark.parametrize('plane', ['xy', 'yz', 'xz'])
def test_hypotrochoid_in_each_plane_starts_on_its_axis_with_its_shape(plane):
    ref = HypotrochoidReference(0.1, 0.06, 0.04, 4.0, plane, centre=[0.4, 0.0, 0.4])
    ref.arm(np.zeros(3))
    ref.evaluate(0.0)
    a, b, normal = {'xy': (0, 1, 2), 'yz': (1, 2, 0), 'xz': (0, 2, 1)}[plane]
    expected = np.array([0.4, 0.0, 0.4])
    expected[a] += 0.1 - 0.06 + 0.04
    np.testing.assert_allclose(ref.x, expected)
    samples = []
    for t in np.linspace(0.0, 12.0, 400):
        ref.evaluate(t)
        samples.append(ref.x.copy())
    samples = np.array(samples)
    assert np.ptp(samples[:, normal]) == 0.0
    radius = np.linalg.norm(samples[:, [a, b]] - expected[[a, b]] + [0.08, 0.0], axis=1)
    assert radius.max() == pytest.approx(0.08, abs=1e-3) and radius.min() == pytest.approx(0.0, abs=2e-3)


@pytest.mark.parametrize('plane', ['xy', 'yz', 'xz'])
def test_hypotrochoid_derivatives_are_consistent(plane):
    ref = HypotrochoidReference(0.1, 0.06, 0.04, 4.0, plane, centre=[0.4, 0.0, 0.4])
    ref.arm(np.zeros(3))
    assert_derivatives_consistent(ref, [0.0, 0.7, 3.1])


def test_hypotrochoid_without_centre_starts_at_the_measured_position():
    ref = HypotrochoidReference(0.1, 0.06, 0.04, 4.0)
    ref.arm(np.array([0.5, 0.1, 0.3]))
    ref.evaluate(0.0)
    np.testing.assert_allclose(ref.x, [0.5, 0.1, 0.3])


def test_a_stacked_reference_evaluates_each_member_in_its_block():
    position = QuinticReference([0.4, -0.2, 0.45], [0.45, 0.25, 0.55], 3.0, 3)
    stack = StackedReference([position, SineReference(None, 0.01, 10.0, 2)], (3, 2))
    stack.arm(np.array([9.0, 9.0, 9.0, 0.1, 0.2]))
    stack.evaluate(3.0)
    np.testing.assert_allclose(stack.x, [0.45, 0.25, 0.55, 0.1 + 0.01 * math.sin(0.6 * math.pi),
                                         0.2 + 0.01 * math.sin(0.6 * math.pi)])
    assert_derivatives_consistent(stack, [0.5, 1.5, 2.9])


TASK_B = {'task.space': 'task', 'tbg.T_s': [1.5], 'reference.position.type': 'hypotrochoid',
          'reference.position.centre_m': [0.37, 0.0, 0.40], 'reference.position.period_s': 4.0,
          'reference.check_horizon_s': 4.0}


def armed(params, q=HOME_Q):
    config = ControllerConfig.from_parameters(params)
    task, reference = build_task_and_reference(config)
    task.evaluate(q, np.zeros(7))
    reference.arm(task.x)
    return task, reference, config


def test_followable_task_reference_passes_the_check():
    task, reference, config = armed(TASK_B)
    check_task_reference(task, reference, HOME_Q, config.limits, 4.0)


@pytest.mark.parametrize('changes, fragment', [
    ({'reference.position.centre_m': [1.2, 0.0, 0.4]}, 'reach'),                          # out of reach
    ({'reference.position.R_m': 0.15, 'reference.position.r_m': 0.06, 'reference.position.d_m': 0.02,
      'reference.position.period_s': 0.3, 'reference.position.centre_m': [0.3, 0.0, 0.4]}, 'speeds'),  # too fast
    ({'reference.joints.amplitude_rad': [0.5], 'reference.joints.start_rad': [2.8, 0.0]},
     'joint 3'),                                                                           # joint 3 limit
    ({'reference.position.type': 'quintic', 'reference.position.start_m': [0.3, 0.0, 0.59],
      'reference.position.goal_m': [0.1, 0.0, 0.2], 'reference.position.duration_s': 4.0,
      'reference.joints.type': 'hold'}, r'joint 4\).*inside'),                            # elbow leaves limits
])
def test_references_that_cannot_be_followed_are_refused_before_the_run(changes, fragment):
    params = {**TASK_B, **changes}
    task, reference, config = armed(params)
    with pytest.raises(ConfigError, match=fragment):
        check_task_reference(task, reference, HOME_Q, config.limits, 4.0)
    with pytest.raises(ConfigError):                      # the controller refuses to arm on it
        SitController(config).arm(0.0, HOME_Q, np.zeros(7))
