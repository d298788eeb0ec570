"""Input limits: the clip equals the paper's median form; the rate limit holds on every tick."""
import numpy as np

from sit_controller.core.saturation import InputLimiter, saturation_median_form
from sit_controller.models import DTAU_MAX_NM_S, TAU_MAX_NM


def test_clip_equals_median_form():
    rng = np.random.default_rng(0)
    u_max = TAU_MAX_NM
    for _ in range(200):
        tau = rng.normal(scale=100.0, size=7)
        tau[rng.integers(7)] = 0.0
        np.testing.assert_allclose(saturation_median_form(tau, -u_max, u_max), np.clip(tau, -u_max, u_max),
                                   rtol=1e-15, atol=0.0)


def test_asymmetric_limits_median_form():
    tau = np.array([-5.0, 5.0, 0.5, -0.5])
    np.testing.assert_allclose(saturation_median_form(tau, np.full(4, -1.0), np.full(4, 2.0)),
                               [-1.0, 2.0, 0.5, -0.5])


def test_rate_limit_never_exceeds_one_nm_per_tick():
    limiter = InputLimiter(TAU_MAX_NM, DTAU_MAX_NM_S, 0.001)
    rng = np.random.default_rng(1)
    previous = np.zeros(7)
    for k in range(2000):
        tau = rng.normal(scale=200.0, size=7) if k % 3 else np.where(rng.random(7) < 0.5, 1e6, -1e6)
        u = limiter.apply(tau).copy()
        assert np.all(np.abs(u - previous) <= 1.0 + 1e-12)
        assert np.all(np.abs(u) <= TAU_MAX_NM)
        previous = u


def test_masks_report_which_clip_acted():
    limiter = InputLimiter(TAU_MAX_NM, DTAU_MAX_NM_S, 0.001)
    u = limiter.apply(np.array([0.5, 3.0, 100.0, 0.0, 0.0, 0.0, -20.0]))
    np.testing.assert_allclose(u, [0.5, 1.0, 1.0, 0, 0, 0, -1.0])
    np.testing.assert_array_equal(limiter.saturated, [0, 0, 1, 0, 0, 0, 1])
    np.testing.assert_array_equal(limiter.rate_limited, [0, 1, 1, 0, 0, 0, 1])
    assert limiter.saturated_any and limiter.rate_limited_any
    limiter.apply(np.array([0.5, 1.5, 1.5, 0.0, 0.0, 0.0, -1.5]))     # inside both windows
    assert not limiter.saturated_any and not limiter.rate_limited_any


def test_non_finite_torques_never_pass():
    limiter = InputLimiter(TAU_MAX_NM, DTAU_MAX_NM_S, 0.001)
    u = limiter.apply(np.array([np.inf, -np.inf, np.nan, 0.5, 0.0, 0.0, 0.0]))
    np.testing.assert_array_equal(u, [1.0, -1.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    assert limiter.saturated[:3].all()
