"""core.stability: the circle-criterion bound L* holds in simulation of the discrete loop it models, for gain
sequences varying anywhere in the sector, and the constant-gain loop just past its limit diverges."""
import numpy as np
import pytest

from sit_controller.core import stability
from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import sliding_gain_max
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.warmup import CONFIG_DIR

PERIOD_S = 0.001
CASES = [(0.025, 100.0, 1), (0.025, 100.0, 2), (0.025, 56.0, 3), (0.1, 0.0, 2), (0.1, 56.0, 2), (0.1, 100.0, 3)]


def simulate(gains, k_dt, gain, delay, ticks):
    """|x| after the gain sequence (cycled for `ticks`), from q = 1, everything else 0."""
    x = np.zeros(4 + delay)
    x[0] = 1.0
    a_open = stability.closed_loop_matrix(0.0, k_dt, gain, delay)     # A(lambda) = A(0) + lambda (A(1) - A(0))
    a_slope = stability.closed_loop_matrix(1.0, k_dt, gain, delay) - a_open
    for k in range(ticks):
        x = (a_open + gains[k % len(gains)] * a_slope) @ x
    return float(np.linalg.norm(x))


def constant_gain_limit(k_dt, gain, delay):
    low, high = 0.0, 8.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stability.linear_loop_stable(middle, k_dt, gain, delay) else (low, middle)
    return low


@pytest.mark.parametrize('k_dt, cutoff_hz, delay', CASES)
def test_inside_the_bound_any_gain_sequence_in_the_sector_decays(k_dt, cutoff_hz, delay):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    loop_gain_lo = 0.5 * constant_gain_limit(k_dt, gain, delay)
    bound = stability.loop_gain_max(loop_gain_lo, k_dt, gain, delay)
    assert bound > loop_gain_lo
    assert not stability.circle_criterion_holds(loop_gain_lo, 1.02 * bound, k_dt, gain, delay)
    hi = 0.98 * bound
    rng = np.random.default_rng(7)
    sequences = [rng.uniform(loop_gain_lo, hi, 4000),                   # anywhere in the sector
                 rng.choice([loop_gain_lo, hi], 4000)]                   # switching between its edges
    sequences += [np.repeat([loop_gain_lo, hi], period) for period in (1, 2, 3, 5, 8)]   # periodic switching
    for gains in sequences:
        assert simulate(gains, k_dt, gain, delay, 4000) < 1e-3


@pytest.mark.parametrize('k_dt, cutoff_hz, delay', CASES)
def test_the_bound_is_below_the_constant_gain_limit_past_which_the_loop_diverges(k_dt, cutoff_hz, delay):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    limit = constant_gain_limit(k_dt, gain, delay)
    assert stability.loop_gain_max_for_ratio(1.0 / 1.35, k_dt, gain, delay) < limit
    assert simulate([1.02 * limit], k_dt, gain, delay, 4000) > 10.0
    assert simulate([0.98 * limit], k_dt, gain, delay, 20000) < 1.0


def test_the_bound_shrinks_with_delay_a_lower_cutoff_and_a_larger_k():
    def bound(k_dt=0.025, cutoff_hz=100.0, delay=2):
        return stability.loop_gain_max_for_ratio(1.0 / 1.35, k_dt, stability.filter_gain(cutoff_hz, PERIOD_S), delay)
    assert bound(delay=1) > bound(delay=2) > bound(delay=3)
    assert bound(cutoff_hz=0.0) > bound(cutoff_hz=100.0) > bound(cutoff_hz=56.0)
    assert bound(k_dt=0.025) > bound(k_dt=0.1)


def test_the_filter_lags_by_its_discrete_group_delay_not_the_continuous_one():
    """F(z) = g z / (z - (1 - g)): group delay (1 - g) / g ticks at low frequency (1.14 ms at 100 Hz, not
    1 / (2 pi f_c) = 1.6 ms), phase from the transfer itself."""
    gain = stability.filter_gain(100.0, PERIOD_S)
    theta = 1e-4
    z = np.exp(1j * theta)
    phase = np.angle(gain * z / (z - (1.0 - gain)))
    assert -phase / theta == pytest.approx((1.0 - gain) / gain, rel=1e-3)
    assert (1.0 - gain) / gain * PERIOD_S < 0.9 / (2.0 * np.pi * 100.0)


def shipped(name):
    return read_node_parameters(CONFIG_DIR / name)


def _shipped_k_sliding_max() -> float:
    p = ControllerConfig.from_parameters(shipped('controller_joint_space.yaml')).parameters
    return sliding_gain_max(p['control_period_s'], p['limits.tau_max_nm'], p['limits.dtau_max_nm_s'],
                            p['limits.worst_case_delay_ticks'], p['friction.coulomb_nm'])


SHIPPED_K_SLIDING_MAX = _shipped_k_sliding_max()   # with the shipped friction feed-forward's rate


@pytest.mark.parametrize('name', ['controller_joint_space.yaml', 'controller_task_space.yaml'])
def test_shipped_gains_are_inside_the_set_with_headroom_for_the_barrier(name):
    config = ControllerConfig.from_parameters(shipped(name))
    assert config.coefficient_max() > 4.0 * config.gains.rho / config.gains.omega


@pytest.mark.parametrize('change, words', [
    ({'filter.cutoff_hz': 56.0}, ['gains.rho', 'rho <=', 'filter.cutoff_hz = 56']),
    ({'limits.worst_case_delay_ticks': 3}, ['gains.K[0]', 'worst_case_delay_ticks = 3', 'phase margin']),
    ({'gains.K': [26.0] * 7}, ['gains.K[0]', f'[0.1, {SHIPPED_K_SLIDING_MAX:.4g}]', 'feed-forward']),
    ({'gains.K': [100.001] * 7}, ['gains.K[0]', '[0.1, 100]']),
])
def test_a_set_just_outside_a_bound_is_refused_in_one_line(change, words):
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**shipped('controller_joint_space.yaml'), **change})
    message = str(refused.value)
    assert '\n' not in message and all(word in message for word in words)


def test_rho_at_its_reported_bound_is_accepted_and_just_above_it_refused():
    flat = {**shipped('controller_joint_space.yaml'), 'filter.cutoff_hz': 56.0, 'disturbance_estimate.rate': 0.0}
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters(flat)
    rho_max = float(str(refused.value).split('rho <= ')[1].split()[0])
    ControllerConfig.from_parameters({**flat, 'gains.rho': 0.99 * rho_max})
    with pytest.raises(ConfigError):
        ControllerConfig.from_parameters({**flat, 'gains.rho': 1.01 * rho_max})
