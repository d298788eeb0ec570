"""state_input: every bad-message verdict (reason, reaction, detail), reordering handled exactly, and
property-based tests (bounded example counts) of the judgement alone and combined with the core."""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.ros.decisions.state_input import StateInput, stamp_s
from sit_controller.ros.decisions.state_verdicts import ACCEPTED, VERDICTS, Action, Reporter

from strategies import valid_gains

CONFIG = ControllerConfig.from_parameters({'reference.type': 'hold'})
LIM = CONFIG.limits
NAMES = list(CONFIG.joint_names)
HOME = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
DQ = [0.01, -0.02, 0.03, -0.04, 0.05, -0.06, 0.07]


def make_input(**kwargs) -> StateInput:
    kwargs.setdefault('max_gap_s', 0.02)
    return StateInput(NAMES, LIM.q_min_rad, LIM.q_max_rad, LIM.dq_max_rad_s, **kwargs)


def with_value(values, i, value):
    values = list(values)
    values[i] = value
    return values


# ------------------------------------------------------------------ one case per verdict
BAD = {   # reason -> (names, stamp offset, position, velocity) of a message after a good one at t = 1 s
    'stamp_invalid': (NAMES, math.nan, HOME, DQ),
    'duplicate_joints': (NAMES + ['fr3_joint3'], 0.001, HOME + [0.0], DQ + [0.0]),
    'missing_joints': (NAMES[:6], 0.001, HOME[:6], DQ[:6]),
    'position_length': (NAMES, 0.001, HOME[:5], DQ),
    'velocity_missing': (NAMES, 0.001, HOME, []),
    'velocity_length': (NAMES, 0.001, HOME, DQ[:3]),
    'non_finite': (NAMES, 0.001, with_value(HOME, 2, math.nan), DQ),
    'not_newer': (NAMES, 0.0, HOME, DQ),
    'stamp_backwards': (NAMES, -0.005, HOME, DQ),
    'stamp_jump': (NAMES, 0.5, HOME, DQ),
    'position_outside_limits': (NAMES, 0.001, with_value(HOME, 3, -0.05), DQ),    # joint 4 above -0.1518
    'velocity_absurd': (NAMES, 0.001, HOME, with_value(DQ, 4, -2.01 * 5.26)),
}
REACTIONS = {'stamp_jump': Action.RESTART, 'position_outside_limits': Action.FAULT, 'velocity_absurd': Action.FAULT}


@pytest.mark.parametrize('reason', sorted(BAD))
def test_each_bad_message_gets_its_own_verdict(reason):
    r = make_input()
    assert r.check(NAMES, 1.0, HOME, DQ) is ACCEPTED
    q_before, t_before = r.q.copy(), r.t_s
    names, offset, position, velocity = BAD[reason]
    verdict = r.check(names, 1.0 + offset, position, velocity)
    assert verdict.reason == reason
    assert verdict.action == REACTIONS.get(reason, Action.IGNORE)
    assert verdict is VERDICTS[reason]
    assert r.detail                                   # a description for the log line
    if verdict.action == Action.IGNORE:                      # the state is not used: q and time untouched
        assert np.array_equal(r.q, q_before) and r.t_s == t_before and r.fault is None
    else:                                             # used (re-armed from) or reported
        assert r.t_s == 1.0 + offset and np.array_equal(r.q, np.array(position))
    assert (r.fault == reason) == (verdict.action == Action.FAULT)


def test_a_non_finite_value_is_rejected_naming_its_joint():
    for value in (math.nan, math.inf, -math.inf):
        for where in ('position', 'velocity'):
            r = make_input()
            position = with_value(HOME, 6, value) if where == 'position' else HOME
            velocity = with_value(DQ, 6, value) if where == 'velocity' else DQ
            assert r.check(NAMES, 1.0, position, velocity).reason == 'non_finite'
            assert 'fr3_joint7' in r.detail


def test_the_details_name_the_problem():
    r = make_input()
    r.check(NAMES, 1.0, HOME, DQ)
    r.check(NAMES[:6], 1.001, HOME[:6], DQ[:6])
    assert 'fr3_joint7' in r.detail
    r.check(NAMES, 1.002, with_value(HOME, 3, -0.05), DQ)
    assert 'fr3_joint4' in r.detail and '-0.05' in r.detail and '-0.1518' in r.detail


def test_joints_are_matched_by_name_ignoring_extra_ones():
    """Reordered joints are handled (matched by name), extra names ignored: same q, dq, same u."""
    rng = np.random.default_rng(3)
    order = [6, 2, 0, 5, 1, 4, 3]
    r_ordered, r_shuffled = make_input(), make_input()
    c_ordered, c_shuffled = SitController(CONFIG), SitController(CONFIG)
    for k in range(200):
        q = np.array(HOME) + 0.05 * rng.standard_normal(7)
        dq = 0.3 * rng.standard_normal(7)
        t = 1.0 + 0.001 * k
        assert r_ordered.check(NAMES, t, q.tolist(), dq.tolist()) is ACCEPTED
        names = [NAMES[i] for i in order] + ['fr3_finger_joint1']
        verdict = r_shuffled.check(names, t, [q[i] for i in order] + [0.04], [dq[i] for i in order] + [math.nan])
        assert verdict.accepted and r_shuffled.unknown_names == ('fr3_finger_joint1',)
        assert np.array_equal(r_ordered.q, r_shuffled.q) and np.array_equal(r_ordered.dq, r_shuffled.dq)
        if k == 0:
            c_ordered.arm(t, r_ordered.q, r_ordered.dq)
            c_shuffled.arm(t, r_shuffled.q, r_shuffled.dq)
        u1 = c_ordered.step(t, r_ordered.q, r_ordered.dq)
        u2 = c_shuffled.step(t, r_shuffled.q, r_shuffled.dq)
        assert np.array_equal(u1, u2)
    assert np.abs(u1).max() > 0.0
    assert r_shuffled.messages_with_unknown_names == 200 and r_ordered.messages_with_unknown_names == 0


def test_numpy_arrays_in_are_the_same_as_lists():
    r_list, r_array = make_input(), make_input()
    order = [1, 0, 2, 3, 4, 5, 6]
    names = [NAMES[i] for i in order]
    q, dq = [HOME[i] for i in order], [DQ[i] for i in order]
    assert r_list.check(names, 1.0, q, dq).accepted
    assert r_array.check(names, 1.0, np.array(q), np.array(dq)).accepted
    assert np.array_equal(r_list.q, r_array.q) and np.array_equal(r_list.q, HOME)


def read_only_view(values) -> np.ndarray:
    """values as the fast path's decoder gives them: a read-only float64 view into message bytes."""
    return np.frombuffer(np.asarray(values, dtype=float).tobytes(), np.float64)


@pytest.mark.parametrize('reason', [None, *sorted(BAD)])
def test_every_array_form_is_judged_alike(reason):
    """The compiled gather of float64 vectors (bounds.gather_inside) gives the verdict, detail and
    q, dq of the list path, for the good state and every bad one, with reordered joints."""
    order = [6, 2, 0, 5, 1, 4, 3]
    names, offset, position, velocity = BAD[reason] if reason else (NAMES, 0.001, HOME, DQ)
    if len(names) == len(NAMES):
        names, position, velocity = ([v[i] for i in order] if len(v) == len(NAMES) else v
                                     for v in (names, position, velocity))
    seen = []
    for form in (list, np.array, read_only_view):
        r = make_input()
        assert r.check([NAMES[i] for i in order], 1.0, form([HOME[i] for i in order]),
                       form([DQ[i] for i in order])).accepted
        verdict = r.check(names, 1.0 + offset, form(position), form(velocity))
        seen.append((verdict.reason, r.detail, r.q.tolist(), r.dq.tolist(), r.t_s))
    assert seen[0][0] == reason and seen[1] == seen[0] and seen[2] == seen[0]


def test_fault_latches_until_cleared_from_a_safe_state():
    r = make_input()
    assert r.check(NAMES, 1.0, HOME, DQ).accepted
    assert r.check(NAMES, 1.001, HOME, with_value(DQ, 0, 6.0)).action == Action.FAULT       # 6 > 2 x 2.62
    assert r.check(NAMES, 1.002, HOME, DQ) is VERDICTS['fault_latched']              # safe, still latched
    assert VERDICTS['fault_latched'].action == Action.ZERO
    assert r.check(NAMES, 1.003, with_value(HOME, 0, 3.0), DQ).action == Action.FAULT      # outside again
    assert r.fault == 'velocity_absurd'                                              # the first is kept
    assert 'still outside' in r.clear_fault() and r.fault is not None                # refused while outside
    assert r.check(NAMES, 1.004, HOME, DQ).action == Action.ZERO
    assert r.clear_fault() is None and r.fault is None
    assert r.check(NAMES, 1.005, HOME, DQ) is ACCEPTED


def test_the_velocity_threshold_is_twice_dq_max_inclusive():
    r = make_input()
    at_limit = list(LIM.q_max_rad)
    assert r.check(NAMES, 1.0, at_limit, list(2.0 * LIM.dq_max_rad_s)).accepted       # on the boundary: inside
    assert r.check(NAMES, 1.001, at_limit, list(-2.0 * LIM.dq_max_rad_s)).accepted


def test_a_position_past_the_limit_by_any_amount_is_a_fault():
    r = make_input()
    at_limit = list(LIM.q_max_rad)
    assert r.check(NAMES, 1.0, with_value(at_limit, 0, LIM.q_max_rad[0] + 1e-9), DQ).action == Action.FAULT


def test_a_stamp_gap_above_max_gap_is_a_jump():
    r = make_input(max_gap_s=0.125)                                         # binary-exact stamps below
    assert r.check(NAMES, 1.0, HOME, DQ).accepted
    assert r.check(NAMES, 1.125, HOME, DQ).accepted                     # = max_gap: not a jump
    assert r.check(NAMES, 1.25001, HOME, DQ).reason == 'stamp_jump'


def test_forget_time_accepts_an_earlier_stamp_after_a_stale_disarm():
    r = make_input(max_gap_s=0.125)
    assert r.check(NAMES, 1.0, HOME, DQ).accepted
    r.forget_time()                                                     # after a stale disarm
    assert r.check(NAMES, 0.5, HOME, DQ).accepted                       # a restarted clock arms again


def test_without_limits_only_content_is_judged():
    r = StateInput(NAMES)
    assert r.check(NAMES, 1.0, [10.0] * 7, [100.0] * 7).accepted


def test_reporter_throttles_each_reason_counting_what_it_held_back():
    rep = Reporter(period_s=1.0)
    v_nan, v_old = VERDICTS['non_finite'], VERDICTS['stamp_backwards']
    assert 'non_finite' in rep.line(v_nan, 'x', 0.0)
    assert rep.line(v_nan, 'x', 0.5) is None and rep.line(v_nan, 'x', 0.6) is None
    assert 'stamp_backwards' in rep.line(v_old, 'y', 0.7)               # another reason: its own budget
    line = rep.line(v_nan, 'x', 1.2)
    assert line and '+2 more' in line
    assert 'until re-armed' in rep.line(VERDICTS['position_outside_limits'], 'z', 0.0)


def test_stamp_s_is_seconds_of_a_builtin_time():
    class Stamp:
        sec, nanosec = 3, 500_000_000
    assert stamp_s(Stamp) == 3.5


# ------------------------------------------------------------------ properties
SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)
NAME = st.sampled_from(NAMES + ['fr3_finger_joint1', 'left_fr3_joint1', ''])


@st.composite
def messages(draw, near_home: bool = False):
    """(names, stamp, position, velocity): arbitrary, or mostly well-formed near the home posture."""
    if near_home and draw(st.booleans()):
        order = draw(st.permutations(range(7)))
        extra = draw(st.lists(st.sampled_from(['fr3_finger_joint1', 'fr3_finger_joint2']), max_size=2,
                              unique=True))
        names = [NAMES[i] for i in order] + extra
        small = st.floats(-0.3, 0.3)
        position = [HOME[i] + draw(small) for i in order] + [0.0] * len(extra)
        velocity = [draw(st.floats(-3.0, 3.0)) for _ in order] + [0.0] * len(extra)
        stamp = draw(st.floats(0.0, 0.05))
        if draw(st.integers(0, 9)) == 0:              # now and then one bad value
            target = draw(st.sampled_from([position, velocity]))
            target[draw(st.integers(0, len(target) - 1))] = draw(ANY_FLOAT)
        return names, stamp, position, velocity
    names = draw(st.lists(NAME, max_size=10))
    n = len(names)

    def values():
        if draw(st.booleans()):
            return draw(st.lists(ANY_FLOAT, min_size=n, max_size=n))
        return draw(st.lists(ANY_FLOAT, max_size=12))
    position, velocity = values(), values()
    stamp = draw(st.one_of(ANY_FLOAT, st.floats(0.0, 10.0)))
    return names, stamp, position, velocity


@SETTINGS
@given(batch=st.lists(messages(), min_size=1, max_size=8), as_array=st.booleans())
def test_judgement_of_any_message_uses_only_finite_ordered_states(batch, as_array):
    r = make_input()
    with warnings.catch_warnings():
        warnings.simplefilter('error')                  # no numpy overflow / invalid-value warnings either
        for names, stamp, position, velocity in batch:
            t_before = r.t_s
            if as_array:
                position, velocity = np.array(position, dtype=float), np.array(velocity, dtype=float)
            verdict = r.check(names, stamp, position, velocity)
            assert verdict.reason is None or verdict.reason in VERDICTS
            # used: finite, inside the safe set, in order
            if verdict.action in (Action.STEP, Action.RESTART, Action.ZERO):
                assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.dq))
                assert np.all(r.q >= LIM.q_min_rad) and np.all(r.q <= LIM.q_max_rad)
                assert np.all(np.abs(r.dq) <= 2.0 * LIM.dq_max_rad_s)
                assert r.t_s == stamp and stamp > t_before
                for i, name in enumerate(NAMES):
                    assert r.q[i] == position[list(names).index(name)]
                    assert r.dq[i] == velocity[list(names).index(name)]
            elif verdict.action == Action.FAULT:
                assert r.fault is not None and np.all(np.isfinite(r.q))
            else:
                assert verdict.action == Action.IGNORE and r.t_s == t_before and r.detail




@SETTINGS
@given(params=valid_gains, batch=st.lists(messages(near_home=True), min_size=1, max_size=25))
def test_node_handling_with_the_core_commands_finite_bounded_rate_limited(params, batch):
    """The node's reactions (controller_node._react) on the core: for any message sequence and valid
    parameters every command the law computes is finite, within the torque limits and within the
    rate limit of the previous command sent. The reactions' zero (not armed, RESTART, FAULT) is sent
    at once, not ramped: it is exempt from the rate check here (the robot's limitRate ramps it,
    docs/safety.md), and the law restarts from it (the next command is within the limit of 0)."""
    config = ControllerConfig.from_parameters(dict(params, **{'reference.type': 'hold'}))
    controller = SitController(config)
    r = make_input()
    du_max = config.limits.dtau_max_nm_s * config.control_period_s
    sent = [np.zeros(7)]
    t = 1.0

    def send(u, reaction_zero=False):
        u = np.array(u, dtype=float)
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= config.limits.tau_max_nm)
        if reaction_zero:
            assert not np.any(u)
        else:
            assert np.all(np.abs(u - sent[-1]) <= du_max + 1e-9), (u, sent[-1])
        sent.append(u)

    for names, dt, position, velocity in batch:
        t += dt
        verdict = r.check(names, t, position, velocity)
        if verdict.action == Action.IGNORE:
            if not controller.armed:
                send(np.zeros(7), reaction_zero=True)
            continue
        if verdict.action in (Action.FAULT, Action.ZERO, Action.RESTART):
            controller.disarm()
            send(np.zeros(7), reaction_zero=True)
            if verdict.action != Action.RESTART:
                continue
        if not controller.armed:
            try:
                controller.arm(r.t_s, r.q, r.dq)
            except ConfigError:        # e.g. a hold reference within the reference margin of a limit:
                send(np.zeros(7), reaction_zero=True)   # the node sends zero and waits (supervisor)
                continue
        with np.errstate(all='ignore'):
            send(controller.step(r.t_s, r.q, r.dq))
