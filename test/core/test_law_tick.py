"""core.law_tick's braking surface: K eps near the path, the braking curve far from it, joined with their slope,
and the acceleration a task row may ask of the joints."""
import math

import numpy as np
import pytest

from sit_controller.core.law_tick import braking_surface, row_braking

GAIN_K, BRAKING = 25.0, 10.0
LINEAR_END = BRAKING / GAIN_K**2


@pytest.mark.parametrize('eps', [0.0, 1e-4, -0.3 * LINEAR_END, LINEAR_END])
def test_the_surface_is_the_papers_up_to_its_linear_end(eps):
    assert braking_surface(eps, GAIN_K, BRAKING) == pytest.approx(GAIN_K * eps)


def test_the_surface_is_continuously_differentiable_where_the_curve_starts():
    h = 1e-9
    below, above = braking_surface(LINEAR_END - h, GAIN_K, BRAKING), braking_surface(LINEAR_END + h, GAIN_K, BRAKING)
    assert above == pytest.approx(below, abs=1e-7)
    slope = (braking_surface(LINEAR_END + 1e-6, GAIN_K, BRAKING) - braking_surface(LINEAR_END, GAIN_K, BRAKING)) / 1e-6
    assert slope == pytest.approx(GAIN_K, rel=1e-4)


@pytest.mark.parametrize('eps', [2 * LINEAR_END, 0.1, 0.5, -0.24])
def test_the_speed_on_the_curve_stops_at_the_braking_deceleration_before_the_path(eps):
    speed = braking_surface(eps, GAIN_K, BRAKING)
    assert math.copysign(1.0, speed) == math.copysign(1.0, eps)
    assert speed**2 / (2 * BRAKING) == pytest.approx(abs(eps) - LINEAR_END / 2)
    assert abs(speed) < GAIN_K * abs(eps)


def test_a_task_row_brakes_at_what_its_slowest_joint_allows():
    braking = np.array([10.0, 40.0, 5.0])
    W = np.array([[1.0, 0.0, 0.5], [2.0, 1.0, 0.0], [0.0, 0.0, 0.25]])
    assert row_braking(0, W, braking, False) == pytest.approx(min(10.0 / 1.0, 40.0 / 2.0))
    assert row_braking(2, W, braking, False) == pytest.approx(min(10.0 / 0.5, 5.0 / 0.25))
    assert row_braking(1, W, braking, True) == 40.0
