"""TBG generators: boundary values and derivatives, and agreement of the in-place evaluator."""
import numpy as np
import pytest

from sit_controller.core.generators import TimeBasedGenerator, h1_h2


@pytest.mark.parametrize('horizon_s', [0.5, 1.5, 4.0])
def test_h1_h2_boundary_conditions(horizon_s):
    h1, h1d, h1dd, h2, h2d, h2dd = h1_h2(0.0, horizon_s)
    assert (h1, h1d, h1dd, h2, h2d, h2dd) == pytest.approx((1.0, 0.0, 0.0, 0.0, 1.0, 0.0), abs=1e-12)
    for t in (horizon_s, 1.5 * horizon_s, 10 * horizon_s):
        assert np.allclose(h1_h2(t, horizon_s), 0.0, atol=1e-12)


@pytest.mark.parametrize('horizon_s', [0.7, 4.0])
def test_derivatives_match_finite_differences(horizon_s):
    step = 1e-6
    for t in np.linspace(0.05, 0.95, 7) * horizon_s:
        lo, mid, hi = h1_h2(t - step, horizon_s), h1_h2(t, horizon_s), h1_h2(t + step, horizon_s)
        for value, first, second in ((0, 1, 2), (3, 4, 5)):
            assert (hi[value] - lo[value]) / (2 * step) == pytest.approx(mid[first], rel=1e-6, abs=1e-8)
            assert (hi[first] - lo[first]) / (2 * step) == pytest.approx(mid[second], rel=1e-5, abs=1e-6)


def test_in_place_generator_equals_formulas():
    rng = np.random.default_rng(3)
    horizons = np.array([1.0, 1.0, 2.0, 2.0, 2.0, 4.0, 4.0])
    e0, e_dot0 = rng.normal(size=7), rng.normal(size=7)
    gen = TimeBasedGenerator(horizons)
    gen.start(e0, e_dot0)
    for t in (0.0, 0.3, 1.0, 1.7, 3.9, 4.0, 9.0):
        gen.evaluate(t)
        h1, h1d, _, h2, h2d, _ = h1_h2(t, horizons)
        np.testing.assert_allclose(gen.r, h1 * e0 + h2 * e_dot0, atol=1e-14)
        np.testing.assert_allclose(gen.r_dot, h1d * e0 + h2d * e_dot0, atol=1e-14)
