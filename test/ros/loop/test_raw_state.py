"""raw_state.RawStateJudge (the fast path's judgement of serialized states, mostly one compiled call)
gives what a full decode and StateInput.check give, message after message: the same verdict,
detail, state, stamp and latched fault, and a CdrError for the same bytes; and it does take the
compiled route for the usual message."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip('rclpy')
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from sit_controller.core.config import ControllerConfig
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.loop import cdr
from sit_controller.ros.loop.raw_state import RawStateJudge

LIM = ControllerConfig.from_parameters({'reference.type': 'hold'}).limits
NAMES = [f'fr3_joint{i}' for i in range(1, 8)]
HOME = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])


def make_input() -> StateInput:
    return StateInput(NAMES, LIM.q_min_rad, LIM.q_max_rad, LIM.dq_max_rad_s, max_gap_s=0.02)


def serialized(names, stamp_ns, position, velocity, frame_id='') -> bytes:
    msg = JointState(name=list(names), position=[float(v) for v in position],
                     velocity=[float(v) for v in velocity], effort=[0.0] * len(position))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = frame_id
    return bytes(serialize_message(msg))


def full_verdict(raw: bytes, decoder: cdr.JointStateDecoder, state_input: StateInput):
    decoder.decode(raw)
    return state_input.check(decoder.names, decoder.sec + decoder.nanosec * 1e-9, decoder.position, decoder.velocity)


def outcome(route, raw, state_input):
    try:
        verdict = route(raw)
    except cdr.CdrError as err:
        return ('CdrError', str(err))
    return (verdict.reason, verdict.action, state_input.detail if verdict.reason else '', state_input.t_s,
            state_input.q.tobytes(), state_input.dq.tobytes(), state_input.fault, state_input.shape_accepted)


def _with(values, i, value):
    values = values.copy()
    values[i] = value
    return values


def _count_changed(raw: bytes, mutation) -> bytes:
    at = cdr.JointStateDecoder()
    at.decode(raw)
    count_at = at.layout[cdr.COUNT_AT + mutation[0] % 3]
    return raw[:count_at] + (mutation[1] % 9).to_bytes(4, 'little') + raw[count_at + 4:]


def _mutated(raw: bytes, mutation) -> bytes:
    data = bytearray(raw)
    data[mutation[0] % len(data)] = mutation[1]
    return bytes(data)


# what a kind changes in a good state 1 ms after the last: (names, q, dq) -> (names, q, dq); the stamp
# step (ns); the bytes
CONTENTS = {
    'permuted': lambda names, q, dq, order: ([names[i] for i in order], q[order], dq[order]),
    'extra_name': lambda names, q, dq, order: (names + ['gripper'], np.r_[q, 0.04], np.r_[dq, 0.0]),
    # a name section longer than cdr.NAMES_CAPACITY: accepted, never gathered
    'long_name': lambda names, q, dq, order: (names + ['g' * 5000], np.r_[q, 0.04], np.r_[dq, 0.0]),
    'missing': lambda names, q, dq, order: (names[:6], q[:6], dq[:6]),
    'short_velocity': lambda names, q, dq, order: (names, q, dq[:3]),
    'no_velocity': lambda names, q, dq, order: (names, q, dq[:0]),
    'nan': lambda names, q, dq, order: (names, _with(q, order[0], math.nan), dq),
    'outside': lambda names, q, dq, order: (names, _with(q, 3, -0.05), dq),
    'absurd_speed': lambda names, q, dq, order: (names, q, _with(dq, 4, 12.0)),
}
STAMP_STEP_NS = {'same_stamp': 0, 'backwards': -3_000_000, 'jump': 500_000_000}
BYTES = {
    'mutated': _mutated,
    'truncated': lambda raw, mutation: raw[:mutation[0] % len(raw)],
    'big_endian': lambda raw, mutation: raw[:1] + b'\x00' + raw[2:],   # what no gathering may read past
    'count': _count_changed,                                           # one count, the length unchanged
}
KINDS = ('good', 'good', 'good', 'frame_id', *CONTENTS, *STAMP_STEP_NS, *BYTES)


def message(kind: str, k: int, stamp_ns: int, rng: np.random.Generator, mutation: tuple[int, int]) -> tuple[bytes, int]:
    """(bytes, the stamp the next good message follows) of one kind."""
    q = HOME + 0.01 * math.sin(0.01 * k)
    dq = np.full(7, 0.02 * math.cos(0.01 * k))
    names, q, dq = CONTENTS.get(kind, lambda *args: args[:3])(list(NAMES), q, dq, rng.permutation(7))
    stamp_ns += STAMP_STEP_NS.get(kind, 1_000_000)
    raw = serialized(names, stamp_ns, q, dq, 'base' if kind == 'frame_id' else '')
    return BYTES.get(kind, lambda raw, mutation: raw)(raw, mutation), stamp_ns


def run_both(kinds, seed: int, mutations):
    rng = np.random.default_rng(seed)
    compiled_input, full_input = make_input(), make_input()
    judge, decoder = RawStateJudge(), cdr.JointStateDecoder()
    stamp_ns = 1_000_000_000
    for k, kind in enumerate(kinds):
        raw, stamp_ns = message(kind, k, stamp_ns, rng, mutations[k % len(mutations)])
        got = outcome(lambda r: judge.judge(r, compiled_input), raw, compiled_input)
        want = outcome(lambda r: full_verdict(r, decoder, full_input), raw, full_input)
        assert got == want, (k, kind)
        if kind in ('outside', 'absurd_speed'):      # the fault latches in both; rearm both alike
            assert compiled_input.clear_fault() == full_input.clear_fault()
    return judge


def test_the_usual_message_takes_the_compiled_route_with_the_same_verdicts():
    """As a driver publishes: the bytes of one encoder (rclpy's serializer leaves padding bytes
    arbitrary, and a message whose name bytes differ is decoded in full)."""
    order = [6, 5, 4, 3, 2, 1, 0]
    encoders = {'good': cdr.JointStateEncoder(NAMES), 'permuted': cdr.JointStateEncoder([NAMES[i] for i in order])}
    kinds = ['good'] * 50 + ['permuted'] * 3 + ['good'] * 20 + ['nan', 'good', 'outside', 'good', 'good']
    compiled_input, full_input = make_input(), make_input()
    judge, decoder = RawStateJudge(), cdr.JointStateDecoder()
    for k, kind in enumerate(kinds):
        q, dq = HOME + 0.01 * math.sin(0.01 * k), np.full(7, 0.02)
        q[k % 7] = math.nan if kind == 'nan' else q[k % 7]
        q[3] = -0.05 if kind == 'outside' else q[3]
        encoder = encoders['permuted' if kind == 'permuted' else 'good']
        ordered = order if kind == 'permuted' else slice(None)
        encoder.position[:], encoder.velocity[:] = q[ordered], dq[ordered]
        encoder.set_stamp(1, 1_000_000 * k)
        raw = encoder.to_bytes()
        assert outcome(lambda r: judge.judge(r, compiled_input), raw, compiled_input) == \
            outcome(lambda r: full_verdict(r, decoder, full_input), raw, full_input), (k, kind)
        if kinds[k - 1] == 'outside':          # the first safe state after it: the ~/rearm clears the latch
            assert compiled_input.clear_fault() is None and full_input.clear_fault() is None
    assert compiled_input.fault is None and compiled_input.t_s == 1 + 1_000_000 * (len(kinds) - 1) * 1e-9
    # decoded in full: the first message of each layout (the first, the first permuted, the first good after)
    assert judge.gathered == len(kinds) - 3


@settings(max_examples=150, deadline=None)
@given(kinds=st.lists(st.sampled_from(KINDS), min_size=1, max_size=40), seed=st.integers(0, 2**31),
       mutations=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=5))
def test_any_sequence_of_messages_gets_the_full_judgement(kinds, seed, mutations):
    run_both(['good'] + kinds + ['good', 'good'], seed, mutations)


def test_a_name_section_past_the_capacity_is_judged_in_full_every_time():
    judge = run_both(['long_name'] * 5, 0, [(0, 0)])
    assert judge.gathered == 0
