"""core.joint_vectors: the compiled tests and running extremes the bridge's forwarder and plant use on
every tick give numpy's answers (NaN and infinities included)."""
import numpy as np
import pytest

from sit_controller.core.joint_vectors import all_finite, any_nonzero, extend_envelope


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_all_finite_refuses_a_non_finite_value_anywhere(bad):
    for i in range(7):
        values = np.array([-1e308, -1.0, -5e-324, 0.0, 5e-324, 1.0, 1e308])    # extreme but finite
        assert all_finite(values)
        values[i] = bad
        assert not all_finite(values)


def test_any_nonzero_is_numpy_any():
    for values in (np.zeros(7), np.array([0.0, -0.0, 1e-300]), np.array([0.0, np.nan]), np.array([-2.0])):
        assert any_nonzero(values) == bool(values.any())


def test_extend_envelope_matches_its_numpy_reference():
    rng = np.random.default_rng(3)
    start = rng.normal(size=7)
    lo, hi, speed = start.copy(), start.copy(), np.zeros(7)
    ref_lo, ref_hi, ref_speed, ref_drift = start.copy(), start.copy(), np.zeros(7), 0.0
    drift = 0.0
    for _ in range(50):
        q, dq = start + rng.normal(scale=0.1, size=7), rng.normal(size=7)
        drift = max(drift, extend_envelope(q, dq, start, lo, hi, speed))
        np.minimum(ref_lo, q, out=ref_lo)
        np.maximum(ref_hi, q, out=ref_hi)
        np.maximum(ref_speed, np.abs(dq), out=ref_speed)
        ref_drift = max(ref_drift, float(np.abs(q - start).max()))
    assert np.array_equal(lo, ref_lo) and np.array_equal(hi, ref_hi) and np.array_equal(speed, ref_speed)
    assert drift == ref_drift > 0.0
