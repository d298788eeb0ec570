"""core.stability and the damping-loop checks of gain_bounds, recomputed independently: the loop is built here
from its recurrences (simulated tick by tick) and from the polynomials of its transfer (roots, the circle
criterion on a grid of its own), with the filter and the rate limiter's lag in series and the disturbance
estimate's integrator in it; the bounds hold in simulation for gain sequences anywhere in the sector, and a set
just inside a bound is accepted, just outside refused."""
from collections import deque

import numpy as np
import pytest

from sit_controller.core import stability
from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import (
    BARRIER_HEADROOM_MIN,
    RATE_LIMIT_CUTOFF_HZ,
    RATE_LIMIT_DELAY_TICKS,
    estimate_rate_max,
    estimate_rate_stable_max,
    heaviest_mode_inertia,
    rho_bounds,
    sliding_gain_max,
)
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.warmup import CONFIG_DIR
from sit_controller.models import JOINT_INERTIA_FLOOR_KG_M2

from strategies import LOOP_CHECKS_ONLY

PERIOD_S = 0.001
LIMITER = stability.filter_gain(RATE_LIMIT_CUTOFF_HZ, PERIOD_S)
# (K dt, filter cutoff, delay, rate-limiter lag gain, estimate rate omega_d dt)
CASES = [(0.025, 100.0, 1, 1.0, 0.0), (0.025, 100.0, 2, 1.0, 0.0), (0.025, 56.0, 3, 1.0, 0.0),
         (0.1, 0.0, 2, 1.0, 0.0), (0.1, 56.0, 2, 1.0, 0.0), (0.1, 100.0, 3, 1.0, 0.0),
         (0.025, 100.0, 3, LIMITER, 0.0), (0.025, 0.0, 1, LIMITER, 0.0),
         (0.025, 100.0, 3, LIMITER, 0.008), (0.025, 100.0, 2, 1.0, 0.008), (0.01, 0.0, 3, LIMITER, 0.004)]
THETA = np.concatenate([np.geomspace(1e-9, 1e-2, 20000), np.linspace(1e-2, np.pi, 20000)])   # the test's own


def polynomials(k_dt, gain, limiter_gain, delay):
    """H(z) = N(z) / D(z) of the loop from its factors: the ZOH double integrator with the PD output
    [2 (z - 1) + kappa (z + 1)] / (2 (z - 1)^2), the two lags g z / (z - 1 + g), r z / (z - 1 + r), z^-n."""
    z = np.polynomial.Polynomial([0.0, 1.0])
    numerator = gain * limiter_gain * z * z * (2.0 * (z - 1.0) + k_dt * (z + 1.0))
    denominator = 2.0 * z ** delay * (z - (1.0 - gain)) * (z - (1.0 - limiter_gain)) * (z - 1.0) ** 2
    return numerator, denominator


def root_radius(loop_gain, k_dt, gain, limiter_gain, delay, estimate_gain=0.0):
    """max |root| of the closed loop's characteristic polynomial: 1 + lambda H + w lambda_0 z H / (z - 1) = 0
    (the estimate updated before the torque uses it), i.e. (z - 1)(D + lambda N) + w lambda_0 z N."""
    n, d = polynomials(k_dt, gain, limiter_gain, delay)
    z = np.polynomial.Polynomial([0.0, 1.0])
    characteristic = (z - 1.0) * (d + loop_gain * n) + estimate_gain * z * n if estimate_gain else d + loop_gain * n
    return float(np.max(np.abs(characteristic.roots())))


def transfer(k_dt, gain, limiter_gain, delay, estimate_gain=0.0, theta=THETA):
    """H_e on the unit circle from the factors of N and D (multiplied out at each z, z - 1 as expm1(j theta)):
    N (z - 1) / ((z - 1) D + w lambda_0 z N)."""
    z = np.exp(1j * theta)
    z_1 = np.expm1(1j * theta)
    numerator = gain * limiter_gain * z * z * (2.0 * z_1 + k_dt * (z + 1.0))
    denominator = 2.0 * z ** delay * (z_1 + gain) * (z_1 + limiter_gain) * z_1 ** 2
    return numerator * z_1 / (z_1 * denominator + estimate_gain * z * numerator)


def criterion_holds(loop_gain_lo, loop_gain_hi, k_dt, gain, limiter_gain, delay, estimate_rate=0.0):
    """The circle criterion for gains in [lo, hi] on one mode, from the polynomials: the constant-gain loop stable
    and min Re[(1 + hi H_e) / (1 + lo H_e)] > 0 on the test's grid."""
    estimate_gain = estimate_rate * loop_gain_lo
    if root_radius(loop_gain_lo, k_dt, gain, limiter_gain, delay, estimate_gain) >= 1.0:
        return False
    h = transfer(k_dt, gain, limiter_gain, delay, estimate_gain)
    return bool(np.min(np.real((1.0 + loop_gain_hi * h) / (1.0 + loop_gain_lo * h))) > 0.0)


def simulate(gains, k_dt, gain, limiter_gain, delay, estimate_gain, ticks):
    """max(|q|, |v|) over the last 10 ticks of the loop's recurrences with the gain sequence (cycled), from q = 1:
    filter this tick's q, v; the estimate e += -w lambda_0 s; a = -lambda s + e; the limiter's lag u += r (a - u);
    u applied n ticks later, held over the tick."""
    q, v, q_f, v_f, e, u = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
    queue = deque([0.0] * delay)
    tail = []
    for k in range(ticks):
        q_f += gain * (q - q_f)
        v_f += gain * (v - v_f)
        s = v_f + k_dt * q_f
        e -= estimate_gain * s
        u += limiter_gain * (-gains[k % len(gains)] * s + e - u)
        queue.append(u)
        applied = queue.popleft()
        q, v = q + v + 0.5 * applied, v + applied
        if k >= ticks - 10:
            tail.append(max(abs(q), abs(v)))
    return max(tail)


def constant_gain_limit(k_dt, gain, limiter_gain, delay, estimate_rate=0.0):
    """The largest lambda whose characteristic polynomial is stable (bisection from 0 to 8)."""
    low, high = 0.0, 8.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        stable = root_radius(middle, k_dt, gain, limiter_gain, delay, estimate_rate * middle) < 1.0
        low, high = (middle, high) if stable else (low, middle)
    return low


@pytest.mark.parametrize('k_dt, cutoff_hz, delay, limiter_gain, estimate_rate', CASES)
def test_the_closed_loop_matrix_has_the_roots_of_the_loops_characteristic_polynomial(k_dt, cutoff_hz, delay,
                                                                                     limiter_gain, estimate_rate):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    for loop_gain in (0.01, 0.1, 0.3, 0.6):
        radius = stability.spectral_radius(loop_gain, k_dt, gain, delay, limiter_gain, estimate_rate * loop_gain)
        assert radius == pytest.approx(root_radius(loop_gain, k_dt, gain, limiter_gain, delay,
                                                   estimate_rate * loop_gain), rel=1e-6)


@pytest.mark.parametrize('k_dt, cutoff_hz, delay, limiter_gain, estimate_rate', CASES)
def test_the_loop_transfer_is_the_product_of_its_factors_with_the_estimate_closed(k_dt, cutoff_hz, delay,
                                                                                  limiter_gain, estimate_rate):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    theta = np.geomspace(1e-6, np.pi, 500)
    estimate_gain = estimate_rate * 0.2
    np.testing.assert_allclose(stability.loop_transfer(theta, k_dt, gain, delay, limiter_gain, estimate_gain),
                               transfer(k_dt, gain, limiter_gain, delay, estimate_gain, theta), rtol=1e-6)


@pytest.mark.parametrize('k_dt, cutoff_hz, delay, limiter_gain, estimate_rate', CASES)
def test_inside_the_bound_any_gain_sequence_in_the_sector_decays(k_dt, cutoff_hz, delay, limiter_gain,
                                                                 estimate_rate):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    loop_gain_lo = 0.5 * constant_gain_limit(k_dt, gain, limiter_gain, delay, estimate_rate)
    bound = stability.mode_gain_max(loop_gain_lo, k_dt, gain, delay, limiter_gain, estimate_rate)
    assert bound > loop_gain_lo
    assert criterion_holds(loop_gain_lo, 0.99 * bound, k_dt, gain, limiter_gain, delay, estimate_rate)
    assert not criterion_holds(loop_gain_lo, 1.01 * bound, k_dt, gain, limiter_gain, delay, estimate_rate)
    hi = 0.98 * bound
    rng = np.random.default_rng(7)
    ticks = 12000 if estimate_rate else 4000      # the estimate's pole settles at about omega_d
    sequences = [rng.uniform(loop_gain_lo, hi, ticks),                  # anywhere in the sector
                 rng.choice([loop_gain_lo, hi], ticks)]                  # switching between its edges
    sequences += [np.repeat([loop_gain_lo, hi], period) for period in (1, 2, 3, 5, 8)]   # periodic switching
    for gains in sequences:
        assert simulate(gains, k_dt, gain, limiter_gain, delay, estimate_rate * loop_gain_lo, ticks) < 1e-3


@pytest.mark.parametrize('k_dt, cutoff_hz, delay, limiter_gain, estimate_rate', CASES)
def test_the_bound_is_below_the_constant_gain_limit_past_which_the_loop_diverges(k_dt, cutoff_hz, delay,
                                                                                limiter_gain, estimate_rate):
    gain = stability.filter_gain(cutoff_hz, PERIOD_S)
    limit = constant_gain_limit(k_dt, gain, limiter_gain, delay)
    if not estimate_rate:
        assert stability.loop_gain_max_for_ratio(1.0 / 1.35, k_dt, gain, delay, limiter_gain) < limit
    assert simulate([1.02 * limit], k_dt, gain, limiter_gain, delay, 0.0, 4000) > 10.0
    assert simulate([0.98 * limit], k_dt, gain, limiter_gain, delay, 0.0, 20000) < 1.0


def _bound(k_dt=0.025, cutoff_hz=100.0, delay=2):
    """L* for a 1 / 1.35 ratio at these k dt, filter cutoff (0: no filter) and delay (ticks)."""
    return stability.loop_gain_max_for_ratio(1.0 / 1.35, k_dt, stability.filter_gain(cutoff_hz, PERIOD_S), delay)


def test_the_bound_shrinks_with_the_delay():
    assert _bound(delay=1) > _bound(delay=2) > _bound(delay=3)


def test_the_bound_shrinks_with_a_lower_cutoff():
    assert _bound(cutoff_hz=0.0) > _bound(cutoff_hz=100.0) > _bound(cutoff_hz=56.0)


def test_the_bound_shrinks_with_a_larger_k():
    assert _bound(k_dt=0.025) > _bound(k_dt=0.1)


def test_the_filter_in_series_with_the_rate_limiter_lags_more_than_the_slower_alone():
    """Both 100 Hz stages in series: a lower constant-gain limit and a lower L* than either alone (the bound of
    the slower one alone was optimistic)."""
    gain = stability.filter_gain(100.0, PERIOD_S)
    series = constant_gain_limit(0.025, gain, LIMITER, 3)
    assert series < 0.97 * constant_gain_limit(0.025, min(gain, LIMITER), 1.0, 3)
    assert stability.linear_loop_stable(0.99 * series, 0.025, gain, 3, LIMITER)
    assert not stability.linear_loop_stable(1.01 * series, 0.025, gain, 3, LIMITER)
    loop_gain_lo = 0.5 * series
    assert (stability.mode_gain_max(loop_gain_lo, 0.025, gain, 3, LIMITER)
            < stability.mode_gain_max(loop_gain_lo, 0.025, min(gain, LIMITER), 3))


def test_the_estimate_in_the_loop_lowers_the_lightest_modes_bound():
    """With the estimate's integrator in H_e the light mode's L* drops (it was taken as unchanged)."""
    gain = stability.filter_gain(100.0, PERIOD_S)
    loop_gain_lo = 0.2
    without = stability.mode_gain_max(loop_gain_lo, 0.025, gain, 3, LIMITER)
    with_estimate = stability.mode_gain_max(loop_gain_lo, 0.025, gain, 3, LIMITER, 0.008)
    assert with_estimate < without
    assert criterion_holds(loop_gain_lo, 0.99 * with_estimate, 0.025, gain, LIMITER, 3, 0.008)
    assert not criterion_holds(loop_gain_lo, 1.01 * with_estimate, 0.025, gain, LIMITER, 3, 0.008)


def test_the_filter_lags_by_its_discrete_group_delay_not_the_continuous_one():
    """F(z) = g z / (z - (1 - g)): group delay (1 - g) / g ticks at low frequency (1.14 ms at 100 Hz, not
    1 / (2 pi f_c) = 1.6 ms), phase from the transfer itself."""
    gain = stability.filter_gain(100.0, PERIOD_S)
    theta = 1e-4
    z = np.exp(1j * theta)
    phase = np.angle(gain * z / (z - (1.0 - gain)))
    assert -phase / theta == pytest.approx((1.0 - gain) / gain, rel=1e-3)
    assert (1.0 - gain) / gain * PERIOD_S < 0.9 / (2.0 * np.pi * 100.0)


def test_the_admissible_nominal_loop_gains_are_an_interval_from_the_heavy_modes_floor():
    """admissible_loop_gains against a fine scan with the test's criterion: inside at 1.01 l_min and 0.99 l_max,
    outside at 0.99 l_min and 1.01 l_max; the low end is where c_lo mu falls to about 0.02 K."""
    gain = stability.filter_gain(100.0, PERIOD_S)
    for k_dt in (0.005, 0.025):
        low, high = stability.admissible_loop_gains(BARRIER_HEADROOM_MIN, k_dt, gain, 3, LIMITER)
        for loop_gain, inside in ((1.01 * low, True), (0.99 * low, False), (0.99 * high, True), (1.01 * high, False)):
            assert criterion_holds(loop_gain, BARRIER_HEADROOM_MIN * loop_gain, k_dt, gain, LIMITER, 3) == inside
        assert 0.01 * k_dt < low < 0.04 * k_dt          # c_lo mu dt < 0.01-0.04 K dt: far below "a few K"


def shipped(name):
    return read_node_parameters(CONFIG_DIR / name)


def shipped_admissible():
    return shipped('controller_joint_space.yaml')


def _shipped_k_sliding_max() -> float:
    p = ControllerConfig.from_parameters(shipped_admissible()).parameters     # the bound does not involve rho
    return sliding_gain_max(p['control_period_s'], p['limits.tau_max_nm'], p['limits.dtau_max_nm_s'],
                            p['limits.worst_case_delay_ticks'], p['friction.coulomb_nm'])


SHIPPED_K_SLIDING_MAX = _shipped_k_sliding_max()   # with the shipped friction feed-forward's rate
SHIPPED_RHO_MAX = rho_bounds(ControllerConfig.from_parameters(shipped_admissible()).parameters)[1]


@pytest.mark.parametrize('name', ['controller_joint_space.yaml', 'controller_task_space.yaml'])
def test_shipped_gains_are_inside_the_set_with_headroom_for_the_barrier(name):
    config = ControllerConfig.from_parameters(shipped(name))
    assert config.coefficient_max() > 4.0 * config.gains.rho / config.gains.omega


@pytest.mark.parametrize('change, words', [
    ({'filter.cutoff_hz': 56.0}, ['gains.rho', 'rho <=', 'filter.cutoff_hz = 56']),
    ({'limits.worst_case_delay_ticks': 3}, ['gains.K[0]', 'worst_case_delay_ticks = 3', 'phase margin']),
    ({'gains.K': [26.0] * 7}, ['gains.K[0]', f'[0.1, {SHIPPED_K_SLIDING_MAX:.4g}]', 'feed-forward']),
    ({'gains.K': [100.001] * 7}, ['gains.K[0]', '[0.1, 100]']),
    ({'gains.rho': 1.01 * SHIPPED_RHO_MAX, 'disturbance_estimate.rate': 0.0},
     ['gains.rho', 'rho <=', 'in series', 'every mode']),
    ({'gains.rho': 1.0, 'gains.omega': 5.0}, ['gains.rho', 'rho >=', 'heaviest']),
    ({'disturbance_estimate.rate': 8.0}, ['disturbance_estimate.rate', 'estimate in the discrete loop']),
])
def test_a_set_just_outside_a_bound_is_refused_in_one_line(change, words):
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**shipped_admissible(), **change})
    message = str(refused.value)
    assert '\n' not in message and all(word in message for word in words)


def reported_range(params):
    """(rho_min, rho_max) read off the refusal of params."""
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters(params)
    message = str(refused.value)
    return float(message.split('rho >= ')[1].split()[0]), float(message.split('rho <= ')[1].split()[0])


def mode_loop_gains(params):
    """dt 4 rho / omega mu for the lightest mode (max G_i / m_i) and the heaviest (1 / m_G), from the models."""
    scale = np.asarray(params['gains.joint_scale'])
    c_lo = 4.0 * params['gains.rho'] / params['gains.omega']
    return (PERIOD_S * c_lo * float(np.max(scale / JOINT_INERTIA_FLOOR_KG_M2)),
            PERIOD_S * c_lo / heaviest_mode_inertia(tuple(scale)))


def loop_holds_on_both_ends(params):
    """The test's criterion on [c_lo, 1.35 c_lo] at the lightest and the heaviest mode, the shipped lags in series
    and the declared delay + the rate limiter's tick."""
    gain = stability.filter_gain(params['filter.cutoff_hz'], PERIOD_S)
    delay = params['limits.worst_case_delay_ticks'] + RATE_LIMIT_DELAY_TICKS
    k_dt = max(params['gains.K']) * PERIOD_S
    return [criterion_holds(lo, BARRIER_HEADROOM_MIN * lo, k_dt, gain, LIMITER, delay)
            for lo in mode_loop_gains(params)]


@pytest.mark.parametrize('change', [{'filter.cutoff_hz': 56.0}, {'gains.rho': 7.0}])   # each outside the range
def test_the_reported_rho_range_is_the_accepted_range(change):
    flat = ControllerConfig.from_parameters({**shipped_admissible(), **LOOP_CHECKS_ONLY,
                                             'disturbance_estimate.rate': 0.0}).parameters
    flat = {**flat, **change}
    rho_min, rho_max = reported_range(flat)
    assert (rho_min, rho_max) == pytest.approx(rho_bounds(flat), rel=1e-3)
    for rho in (1.01 * rho_min, 0.99 * rho_max):
        try:
            ControllerConfig.from_parameters({**flat, 'gains.rho': rho})
        except ConfigError as refused:   # near rho_min the breach damping may bind: not the loop's range
            assert "'gains.rho'" not in str(refused) and 'on a breach the law damps' in str(refused)
        assert loop_holds_on_both_ends({**flat, 'gains.rho': rho}) == [True, True]
    for rho, failing_end in ((0.99 * rho_min, 1), (1.01 * rho_max, 0)):
        with pytest.raises(ConfigError):
            ControllerConfig.from_parameters({**flat, 'gains.rho': rho})
        assert not loop_holds_on_both_ends({**flat, 'gains.rho': rho})[failing_end]


def test_a_lightly_damped_heaviest_mode_is_refused_though_the_lightest_holds():
    """rho = 1 at omega = 5: c_lo mu = 0.8 / m_G on the heaviest mode, below about 0.02 K."""
    params = {**ControllerConfig.from_parameters({**shipped_admissible(), **LOOP_CHECKS_ONLY}).parameters,
              'gains.rho': 1.0, 'gains.omega': 5.0, 'disturbance_estimate.rate': 0.0}
    assert loop_holds_on_both_ends(params) == [True, False]
    _, heaviest = mode_loop_gains(params)
    assert heaviest / PERIOD_S < 0.02 * max(params['gains.K'])
    rho_min, _ = reported_range(params)
    assert rho_min > 1.0


def every_mode(params, modes=40):
    """The nominal loop gains dt c_0 mu of `modes` modes log-spaced from the lightest to the heaviest (the test's
    own spacing), lightest first, with the loop's k_dt, filter gain and delay."""
    lightest, heaviest = mode_loop_gains(params)
    return (np.geomspace(lightest, heaviest, modes), max(params['gains.K']) * PERIOD_S,
            stability.filter_gain(params['filter.cutoff_hz'], PERIOD_S),
            params['limits.worst_case_delay_ticks'] + RATE_LIMIT_DELAY_TICKS)


ESTIMATE_CASES = [{}, {'gains.K': [10.0] * 7},
                  {'gains.rho': 4.0, 'gains.joint_scale': [1.0, 1.0, 1.0, 1.0, 0.138, 0.138, 0.138]},
                  {'limits.worst_case_delay_ticks': 0}, {'limits.worst_case_delay_ticks': 1}]


def estimate_base(changes):
    return ControllerConfig.from_parameters({**shipped_admissible(), **LOOP_CHECKS_ONLY,
                                             'disturbance_estimate.rate': 0.0, **changes}).parameters


@pytest.mark.parametrize('changes', ESTIMATE_CASES)
def test_the_estimate_rate_stability_bound_is_where_the_heaviest_mode_of_the_discrete_loop_loses_stability(changes):
    params = estimate_base(changes)
    bound = estimate_rate_stable_max(params)
    loop_gains, k_dt, gain, delay = every_mode(params)

    def radii(rate):
        return [root_radius(lo, k_dt, gain, LIMITER, delay, rate * PERIOD_S * lo) for lo in loop_gains]
    assert max(radii(0.99 * bound)) < 1.0
    outside = radii(1.01 * bound)
    assert max(outside) >= 1.0 and int(np.argmax(outside)) == len(loop_gains) - 1
    continuous_a = 4.0 * params['gains.rho'] / params['gains.omega'] / heaviest_mode_inertia(
        tuple(params['gains.joint_scale']))
    k = max(params['gains.K'])
    if k > continuous_a:                     # the continuous Routh bound a K / (K - a) is above the discrete one
        assert bound < continuous_a * k / (k - continuous_a)


@pytest.mark.parametrize('changes', ESTIMATE_CASES)
def test_the_estimate_rate_bound_leaves_the_barrier_its_headroom_on_every_mode(changes):
    params = estimate_base(changes)
    bound = estimate_rate_max(params)
    assert bound <= estimate_rate_stable_max(params)
    loop_gains, k_dt, gain, delay = every_mode(params)

    def holds(rate):
        return [criterion_holds(lo, BARRIER_HEADROOM_MIN * lo, k_dt, gain, LIMITER, delay, rate * PERIOD_S)
                for lo in loop_gains]
    assert all(holds(0.99 * bound))
    assert not all(holds(1.01 * bound))
    ControllerConfig.from_parameters({**params, 'disturbance_estimate.rate': 0.99 * bound})
    with pytest.raises(ConfigError) as refused:
        ControllerConfig.from_parameters({**params, 'disturbance_estimate.rate': 1.01 * bound})
    message = str(refused.value)
    assert "parameter 'disturbance_estimate.rate'" in message and '\n' not in message
    assert f'{bound:.4g}' in message


def test_the_cap_with_the_estimate_is_the_lowest_modes_bound():
    """sampled_gain_max with the estimate on: min over the modes of L* / (dt mu), below the cap without it."""
    params = estimate_base({})
    rate = 0.5 * estimate_rate_max(params)
    with_estimate = ControllerConfig.from_parameters({**params, 'disturbance_estimate.rate': rate}).coefficient_max()
    loop_gains, k_dt, gain, delay = every_mode(params)
    c_lo = 4.0 * params['gains.rho'] / params['gains.omega']
    tops = [c_lo * stability.mode_gain_max(lo, k_dt, gain, delay, LIMITER, rate * PERIOD_S) / lo for lo in loop_gains]
    assert with_estimate == pytest.approx(min(tops), rel=2e-3)
    assert with_estimate < ControllerConfig.from_parameters(params).coefficient_max()
