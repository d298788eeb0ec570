"""The SIT law: zeta(0) = 0, the constraint slack, the barrier guard, live retuning, no allocation."""
import tracemalloc

import numba
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.constraints import ConstraintLaw
from sit_controller.core.input_bounds import braking_rad_s2
from sit_controller.core.law import SitController
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S, FRICTION_SMOOTHING_RAD_S, sit_tick
from sit_controller.core.param_spec import ConfigError
from sit_controller.models import HOME_Q, Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD
from sit_controller.models.velocity_limits import lower_joint_velocity_limits_rad_s, upper_joint_velocity_limits_rad_s

RNG = np.random.default_rng(7)


def make_controller(**changes):
    params = {'reference.type': 'hold', 'tbg.T_s': [2.0]}
    params.update(changes)
    return SitController(ControllerConfig.from_parameters(params))


@pytest.mark.parametrize('trial', range(10))
def test_zeta_is_zero_at_arming_for_random_initial_errors(trial):
    goal = HOME_Q + RNG.uniform(-0.4, 0.4, 7)
    ctrl = make_controller(**{'reference.type': 'quintic', 'reference.start_rad': list(goal),
                              'reference.goal_rad': list(HOME_Q), 'reference.duration_s': 3.0})
    q = HOME_Q + RNG.uniform(-0.4, 0.4, 7)
    dq = RNG.uniform(-0.3, 0.3, 7)
    ctrl.arm(0.0, q, dq)
    u = ctrl.step(0.0, q, dq)
    assert np.linalg.norm(ctrl.e) > 0.1          # a real initial error ...
    np.testing.assert_allclose(ctrl.eps, 0.0, atol=1e-14)       # ... that the TBG absorbs
    np.testing.assert_allclose(ctrl.eps_dot, 0.0, atol=1e-14)
    np.testing.assert_allclose(ctrl.zeta, 0.0, atol=1e-14)
    np.testing.assert_allclose(u, 0.0, atol=1e-12)


def test_a_positive_error_gives_a_restoring_negative_torque():
    ctrl = make_controller()
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    q = HOME_Q + 0.001 * np.arange(1, 8)
    ctrl.step(0.001, q, np.zeros(7))
    assert np.all(ctrl.tau < 0.0)                 # positive error -> negative torque


def _constraint_law() -> ConstraintLaw:
    return ConstraintLaw(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD, np.full(7, 2.0), np.full(7, 5.0), 0.05, 0.1, 20.0)


def test_xi_starts_at_zero_inside_the_margin():
    law = _constraint_law()
    for _ in range(50):
        law.start(RNG.uniform(Q_MIN_TIGHT_RAD + 0.05, Q_MAX_TIGHT_RAD - 0.05), RNG.uniform(-0.1, 0.1, 7), np.zeros(7))
        assert not law.start_outside_margin
        np.testing.assert_allclose(law.xi, 0.0, atol=1e-12)


def test_slack_sigma_stays_nonnegative():
    law = _constraint_law()
    for _ in range(50):
        q = RNG.uniform(Q_MIN_TIGHT_RAD + 0.05, Q_MAX_TIGHT_RAD - 0.05)
        dq = RNG.uniform(-0.1, 0.1, 7)
        law.start(q, dq, np.zeros(7))
        assert np.all(law.sigma >= 0.0)
        for _ in range(100):
            q = q + 0.001 * dq
            law.update(q, dq + RNG.normal(scale=0.5, size=7), RNG.normal(size=7), 0.001)
            assert np.all(law.sigma >= 0.0)


def test_start_outside_margin_is_reported():
    law = ConstraintLaw(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD, np.full(7, 2.0), np.full(7, 5.0), 0.05, 0.1, 20.0)
    q = HOME_Q.copy()
    q[3] = Q_MAX_TIGHT_RAD[3] - 0.001          # kappa (q_max - q) = 0.005 < c
    law.start(q, np.zeros(7), np.zeros(7))
    assert law.start_outside_margin


def test_velocity_bounds_shrink_near_position_limit():
    law = ConstraintLaw(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD, np.full(7, 2.0), np.full(7, 5.0), 0.0, 0.1, 20.0)
    q = HOME_Q.copy()
    q[0] = Q_MAX_TIGHT_RAD[0] - 0.1
    law.start(q, np.zeros(7), np.zeros(7))
    assert law.x_hi[0] == pytest.approx(0.5)
    assert law.x_lo[0] == pytest.approx(-2.0)


def _driven_through_the_barrier():
    """A controller stepped from rest through states ever farther outside the barrier and back."""
    ctrl = make_controller()
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    commands = [ctrl.step(0.001 * (k + 1), HOME_Q + scale * 1e-3, np.full(7, scale)).copy()
                for k, scale in enumerate([0.0, 1.0, 10.0, 1e3, 1e6, 0.0])]
    return ctrl, commands


def test_barrier_guard_never_yields_a_non_finite_command():
    ctrl, commands = _driven_through_the_barrier()
    assert np.all(np.isfinite(commands)) and np.all(np.isfinite(ctrl.tau))


def test_barrier_guard_counts_breached_ticks_per_breach_run():
    ctrl, _ = _driven_through_the_barrier()
    assert ctrl.breach_ticks == 4 and ctrl.breach_events == 1
    ctrl.step(0.01, HOME_Q, np.full(7, 5.0))
    assert ctrl.breach_ticks == 5 and ctrl.breach_events == 2


def test_a_live_retune_applies_the_gain():
    ctrl = make_controller()
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    ctrl.apply_parameters({'gains.rho': 4.5})
    assert ctrl.rho == 4.5


def test_a_live_retune_with_one_value_out_of_range_changes_nothing():
    ctrl = make_controller()
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    rho = ctrl.rho
    with pytest.raises(ConfigError, match='gains.rho'):
        ctrl.apply_parameters({'gains.beta': 3.0, 'gains.rho': -1.0})
    assert ctrl.rho == rho and ctrl.constraints.beta == ctrl.config.gains.beta != 3.0


def test_a_live_retune_of_a_read_only_parameter_is_refused():
    ctrl = make_controller()
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    with pytest.raises(ConfigError, match='limits.tau_max_nm'):
        ctrl.apply_parameters({'limits.tau_max_nm': [1.0] * 7})


def test_omega_below_current_zeta_is_refused():
    ctrl = make_controller(**{'gains.omega': 0.65})
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    ctrl.step(0.001, HOME_Q, np.full(7, 0.23))      # |zeta| = 0.23 sqrt(7) = 0.61
    with pytest.raises(ConfigError, match="'gains.omega'.*keeps the present state inside the barrier"):
        ctrl.apply_parameters({'gains.omega': 0.57})   # an accepted value, but inside the present |zeta|
    assert ctrl.omega == 0.65


def _breached():
    ctrl = make_controller(**{'gains.omega': 0.57})
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    ctrl.step(0.001, HOME_Q, np.full(7, 0.23))      # |zeta| = 0.61 > omega: breached
    assert ctrl.in_breach
    return ctrl


def test_in_breach_gains_that_do_not_tighten_the_barrier_still_change():
    ctrl = _breached()
    ctrl.apply_parameters({'gains.rho': 4.5})       # rho does not move the state against the barrier
    assert ctrl.rho == 4.5
    ctrl.apply_parameters({'gains.omega': 0.6})     # widens the barrier, though not enough yet: accepted
    assert ctrl.omega == 0.6


def test_in_breach_a_set_that_tightens_the_barrier_is_refused_naming_omega():
    ctrl = _breached()
    ctrl.apply_parameters({'gains.rho': 4.5, 'gains.omega': 0.6})
    with pytest.raises(ConfigError) as refused:
        ctrl.apply_parameters({'gains.rho': 4.0, 'gains.omega': 0.55})      # accepted alone, tighter than |zeta|
    assert "parameter 'gains.omega' = 0.55" in str(refused.value)
    assert 'keeps the present state inside the barrier' in str(refused.value)
    assert ctrl.rho == 4.5 and ctrl.omega == 0.6


def test_gains_K_that_would_put_the_state_outside_the_barrier_is_refused_by_name():
    ctrl = make_controller(**{'gains.K': [19.0] * 7})
    ctrl.arm(0.0, HOME_Q, np.zeros(7))
    ctrl.step(0.001, HOME_Q + 0.009, np.zeros(7))   # zeta = K eps: |zeta| = 0.009 sqrt(7) K: 0.45 at 19, 0.60 at 25
    with pytest.raises(ConfigError, match="'gains.K'.*keeps the present state inside the barrier"):
        ctrl.apply_parameters({'gains.K': [25.0] * 7})
    assert list(ctrl.K) == [19.0] * 7


def test_reference_outside_limits_is_refused_at_arming():
    goal = HOME_Q.copy()
    goal[3] = Q_MAX_TIGHT_RAD[3] - 0.05
    ctrl = make_controller(**{'reference.type': 'quintic', 'reference.goal_rad': list(goal),
                              'reference.duration_s': 0.05})
    with pytest.raises(ConfigError, match='reference.duration_s'):
        ctrl.arm(0.0, HOME_Q, np.zeros(7))


def test_step_allocates_no_arrays():
    ctrl = make_controller(**{'reference.type': 'quintic', 'reference.goal_rad': list(HOME_Q + 0.1)})
    q, dq = HOME_Q.copy(), np.zeros(7)
    ctrl.arm(0.0, q, dq)
    for k in range(100):
        ctrl.step(0.001 * k, q, dq)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for k in range(100, 1100):
        ctrl.step(0.001 * k, q, dq)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(stat.size_diff for stat in after.compare_to(before, 'filename'))
    assert grown < 2048, f'step() retained {grown} bytes over 1000 ticks'


@pytest.mark.parametrize('space', ['joint', 'task'])
def test_a_tick_on_the_callers_measured_buffer_is_a_step_on_other_arrays_bit_for_bit(space):
    """measured: a controller reading the caller's (2, n) buffer, updated in place as the node's held
    state is, and ticked with tick(t), gives what step(t, q, dq) on other arrays (copies, strided
    views) gives, tick after tick: one compiled entry, whatever the caller's arrays."""
    changes = {'reference.type': 'quintic', 'reference.goal_rad': list(HOME_Q + 0.1), 'reference.duration_s': 0.5}
    if space == 'task':
        changes = {'task.space': 'task'}
    held = np.zeros((2, 7))                        # the caller's buffer, updated in place as the node's is
    shared = SitController(make_controller(**changes).config, measured=held)
    stepped = make_controller(**changes)
    rng = np.random.default_rng(3)
    for k in range(300):
        state = HOME_Q + 0.02 * np.sin(0.01 * k + np.arange(7)), 0.05 * rng.standard_normal(7)
        held[:] = state
        given = tuple(np.repeat(x, 2)[::2] for x in state) if k % 7 == 3 else (state[0].copy(), state[1].copy())
        if k == 0:
            shared.arm(0.0, held[0], held[1])
            stepped.arm(0.0, *given)
        u_shared = shared.tick(0.001 * k).copy()
        u_stepped = stepped.step(0.001 * k, *given)
        assert u_shared.tobytes() == u_stepped.tobytes(), k
        assert shared.state.tobytes() == stepped.state.tobytes(), k
    assert np.abs(u_shared).max() > 0.1            # the law was commanding


def test_a_measured_buffer_of_the_wrong_shape_is_refused_naming_it():
    with pytest.raises(ValueError, match=r'measured: a \(2, 7\) buffer'):
        SitController(ControllerConfig.from_parameters({}), measured=np.zeros((2, 6)))


SMALL_D_MAX_NM = [0.087] * 4 + [0.012] * 3     # 0.1 % of tau_max: the estimate's bound acts within a few ticks


def _formula_tick(ctrl, t_rel_s, dt_s, q, dq, w, w_dot, d_hat, held, feedforward):
    """The law of docs/theory.md ("The law") written out in plain numpy, from the controller's parameters, the
    constraint integrator state (w, w_dot), the disturbance estimate d_hat and the friction feed-forward of the
    previous tick, and the joints the limiter clipped or rate-limited on it (held): (tau, w, w_dot, d_hat,
    feed-forward)."""
    from sit_controller.core.generators import h1_h2
    g, lim, task = ctrl.config.gains, ctrl.config.limits, ctrl.task
    x, x_dot = task.x.copy(), task.x_dot.copy()
    e, e_dot = x - ctrl.reference.x, x_dot - ctrl.reference.x_dot
    h1, h1d, _, h2, h2d, _ = h1_h2(t_rel_s, ctrl.tbg.horizon_s)
    r_dot = h1d * ctrl.tbg.e0 + h2d * ctrl.tbg.e_dot0
    eps = e - (h1 * ctrl.tbg.e0 + h2 * ctrl.tbg.e_dot0)
    eps_dot = e_dot - r_dot
    braking = braking_rad_s2(ctrl.config.parameters)                     # a_j; per row min_j a_j / |W_ji|
    row = braking if task.is_identity else np.array(
        [np.min(braking[task.W[:, i] != 0] / np.abs(task.W[task.W[:, i] != 0, i])) for i in range(eps.size)])
    linear_end = row / g.K**2
    shaped = np.where(np.abs(eps) <= linear_end, g.K * eps,
                      np.sign(eps) * np.sqrt(2.0 * row * np.maximum(np.abs(eps) - 0.5 * linear_end, 0.0)))
    zeta = eps_dot + shaped
    s = np.array([[-1.0], [1.0]])                                         # D = [-I; I]
    speed_bound = np.minimum(lim.dq_max_rad_s, np.stack([-lower_joint_velocity_limits_rad_s(q),
                                                         upper_joint_velocity_limits_rad_s(q)]))
    b = np.minimum(speed_bound, g.kappa * np.stack([q - lim.q_min_rad, lim.q_max_rad - q])) - g.margin_c
    sigma = np.maximum(w + dt_s * w_dot - s * zeta, 0.0)
    xi = s * dq + sigma - b
    gamma = 4.0 * max(1.0, np.linalg.norm(eps), np.linalg.norm(eps_dot),
                      np.linalg.norm(eps) * np.linalg.norm(eps_dot))
    breach = g.omega - np.linalg.norm(zeta) < g.min_margin_fraction * g.omega
    margin = max(g.omega - np.linalg.norm(zeta), g.min_margin_fraction * g.omega)
    c_max = ctrl.config.coefficient_max()                               # core.stability's bound, tested there
    coefficient = min(g.rho * (gamma + np.sqrt(2.0) * np.linalg.norm(xi)) / margin, c_max)
    p = ctrl.config.parameters
    direction = g.joint_scale * (task.W @ zeta)
    d_max = p['disturbance_estimate.max_nm']
    step = dt_s * p['disturbance_estimate.rate'] * 4.0 * g.rho / g.omega
    d_hat = np.where(held | breach, d_hat, np.clip(d_hat - step * direction, -d_max, d_max))
    dq_desired = task.W @ ctrl.reference.x_dot
    step_max = p['friction.coulomb_nm'] / FEEDFORWARD_TRANSITION_S * ctrl.config.control_period_s
    target = p['friction.coulomb_nm'] * np.tanh(dq_desired / FRICTION_SMOOTHING_RAD_S)
    friction = feedforward + np.clip(target - feedforward, -step_max, step_max)
    tau = -coefficient * direction + d_hat + friction
    return tau, sigma + s * zeta, g.beta * (g.alpha * s * zeta - xi), d_hat, friction


@pytest.mark.parametrize('space', ['joint', 'task'])
def test_compiled_tick_equals_the_law_written_in_numpy(space):
    """sit_tick (one numba kernel) against the equations in plain numpy, over ticks in which the
    generators, the constraint integrator and the barrier all take part."""
    if space == 'task':
        from sit_controller.core.params_file import read_node_parameters
        from sit_controller.core.warmup import CONFIG_DIR
        flat = read_node_parameters(CONFIG_DIR / 'controller_task_space.yaml')
        ctrl = SitController(ControllerConfig.from_parameters({**flat, 'disturbance_estimate.max_nm': SMALL_D_MAX_NM}))
        assert ctrl.config.parameters['disturbance_estimate.rate'] > 0.0          # on as shipped
    else:
        ctrl = make_controller(**{'reference.type': 'quintic', 'reference.goal_rad': list(HOME_Q + 0.2),
                                  'reference.duration_s': 3.0, 'gains.braking_rad_s2': [1.0] * 7,
                                  'constraints.reference_margin_rad': 0.2,
                                  'disturbance_estimate.rate': 2.0,
                                  'disturbance_estimate.max_nm': [2 * d for d in SMALL_D_MAX_NM],
                                  'friction.coulomb_nm': [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4]})
    rng = np.random.default_rng(11)
    q, dq = HOME_Q + rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.1, 0.1, 7)
    ctrl.arm(0.0, q, dq)
    cutoff_hz = ctrl.config.parameters['filter.cutoff_hz']           # the measurement low-pass, if on
    gain = 1.0 - np.exp(-2.0 * np.pi * cutoff_hz * ctrl.config.control_period_s) if cutoff_hz else 1.0
    filtered = np.stack([q, dq])
    checked = capped = estimated = projected = curved = 0
    d_max = ctrl.config.parameters['disturbance_estimate.max_nm']
    for k in range(1, 40):
        t_s = 0.001 * k + (0.5 if k > 20 else 0.0)                      # a dt jump too
        q, dq = q + 0.001 * dq, dq + rng.normal(scale=0.05, size=7)
        w, w_dot = ctrl.constraints.w.copy(), ctrl.constraints.w_dot.copy()
        previous_u = ctrl.u.copy()
        d_hat, held = ctrl.disturbance_estimate.copy(), ctrl.limiter.saturated | ctrl.limiter.rate_limited
        feedforward = ctrl.friction_feedforward.copy()
        dt_s = t_s - ctrl.t_prev_s
        q_seen, dq_seen = filtered + gain * (np.stack([q, dq]) - filtered) if gain < 1.0 else (q, dq)
        filtered = np.stack([q_seen, dq_seen])
        ctrl.step(t_s, q, dq)
        tau, w_next, w_dot_next, d_hat_next, feedforward_next = _formula_tick(
            ctrl, t_s - ctrl.t_armed_s, dt_s, q_seen, dq_seen, w, w_dot, d_hat, held, feedforward)
        np.testing.assert_allclose(ctrl.tau, tau, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ctrl.constraints.w, w_next, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ctrl.constraints.w_dot, w_dot_next, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ctrl.disturbance_estimate, d_hat_next, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ctrl.friction_feedforward, feedforward_next, rtol=1e-9, atol=1e-12)
        du = ctrl.limiter.du_max_nm
        expected_u = np.clip(np.clip(tau, -ctrl.limiter.tau_max_nm, ctrl.limiter.tau_max_nm),
                             previous_u - du, previous_u + du)
        np.testing.assert_allclose(ctrl.u, expected_u, rtol=1e-12, atol=1e-12)
        checked += bool(np.any(ctrl.tau != 0.0))
        capped += ctrl.gain_capped
        estimated += bool(np.any(ctrl.disturbance_estimate != d_hat))
        projected += bool(np.any(np.abs(ctrl.disturbance_estimate) == d_max))
        curved += bool(np.any(np.abs(ctrl.eps) > braking_rad_s2(ctrl.config.parameters) / ctrl.config.gains.K**2))
    assert checked > 30                        # the ticks commanded something
    assert capped > 0                          # and the gain bound took part
    assert estimated > 0 and projected > 0     # the estimate moved, and its bound acted
    assert curved > 0 or space == 'task'       # joint space: the braking curve took part


def test_kernel_parameter_groups_cannot_be_swapped():
    """The tick's parameters and its buffers are two records read by field name: passing one for the
    other, or another controller's record, does not compile."""
    c = SitController(ControllerConfig.from_parameters({'reference.type': 'hold', 'tbg.T_s': [0.5]}))
    c.arm(0.0, HOME_Q, np.zeros(7))
    c.step(0.001, HOME_Q, np.zeros(7))
    task, tbg = c.task, c.tbg
    args = [0.002, 0.001, HOME_Q, np.zeros(7), task.stacked, c.reference.stacked, task.W, True, tbg.horizon_s,
            tbg.e0_stacked, tbg.r_stacked]
    with pytest.raises((numba.core.errors.TypingError, KeyError)):   # numba: no such field in the record
        sit_tick(*args, c.state, c.params)
    standalone = ConstraintLaw(*(np.ones(7) for _ in range(4)), 0.05, 0.01, 50.0)
    with pytest.raises((numba.core.errors.TypingError, KeyError)):
        sit_tick(*args, standalone.params, c.state)
