"""Malformed bytes into the hand-written decoders (the 1 kHz paths of both nodes): truncations at
every length, byte mutations of valid messages and random bytes give a CdrError or a decode that
agrees with rclpy's own deserializer and with a fresh decoder (the cached layout of the last
message is never reused for bytes it does not describe); never another exception."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip('rclpy')
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from sit_controller.models import JOINT_NAMES
from sit_controller.ros.loop import cdr

NAMES = list(JOINT_NAMES)


def _joint_state_bytes() -> bytes:
    msg = JointState(name=NAMES, position=[0.1 * i for i in range(len(NAMES))], velocity=[0.0] * len(NAMES),
                     effort=[1.0] * len(NAMES))
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = 'base'
    return bytes(serialize_message(msg))


def _command_bytes() -> bytes:
    msg = Float64MultiArray(data=[0.5 * i for i in range(7)])
    msg.layout.dim = [MultiArrayDimension(label='joints', size=7, stride=7)]
    return bytes(serialize_message(msg))


VALID_STATE, VALID_COMMAND = _joint_state_bytes(), _command_bytes()
LIVE = cdr.JointStateDecoder()           # one decoder across examples, as in the node: its cache is exercised


def _rclpy(raw: bytes, msg_type):
    try:
        return deserialize_message(raw, msg_type)
    except Exception:  # noqa: BLE001  rclpy's deserializer refuses it too (its exception types vary)
        return None


def _check_state(raw: bytes) -> None:
    fresh = cdr.JointStateDecoder()
    try:
        LIVE.decode(raw)
    except cdr.CdrError:
        with pytest.raises(cdr.CdrError):
            fresh.decode(raw)
        return
    fresh.decode(raw)
    for decoder in (LIVE, fresh):
        assert decoder.names == fresh.names and (decoder.sec, decoder.nanosec) == (fresh.sec, fresh.nanosec)
        for field in ('position', 'velocity', 'effort'):
            assert np.array_equal(getattr(decoder, field), getattr(fresh, field), equal_nan=True)
    reference = _rclpy(raw, JointState)
    if reference is not None and all(n.isascii() for n in reference.name):
        assert fresh.names == list(reference.name)
        assert (fresh.sec, fresh.nanosec) == (reference.header.stamp.sec, reference.header.stamp.nanosec)
        for field in ('position', 'velocity', 'effort'):
            assert np.array_equal(getattr(fresh, field), np.asarray(getattr(reference, field)), equal_nan=True)


def _check_command(raw: bytes) -> None:
    try:
        data = cdr.float64_array_data(raw)
    except cdr.CdrError:
        return
    assert data.dtype == np.float64
    reference = _rclpy(raw, Float64MultiArray)
    if reference is not None:
        assert np.array_equal(data, np.asarray(reference.data), equal_nan=True)


@pytest.mark.parametrize('valid, check', [(VALID_STATE, _check_state), (VALID_COMMAND, _check_command)],
                         ids=['JointState', 'Float64MultiArray'])
def test_every_truncation_is_a_cdr_error(valid, check):
    for length in range(len(valid)):
        check(valid[:length])            # the checks themselves allow only CdrError or an agreeing decode
    with pytest.raises(cdr.CdrError):
        cdr.JointStateDecoder().decode(VALID_STATE[:24])   # the 24-byte prefix that raised struct.error
    with pytest.raises(cdr.CdrError):
        cdr.float64_array_data(VALID_COMMAND[:len(VALID_COMMAND) - 1])


mutations = st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=6)


def _mutate(valid: bytes, changes) -> bytes:
    raw = bytearray(valid)
    for position, value in changes:
        raw[position % len(raw)] = value
    return bytes(raw)


@settings(max_examples=400, deadline=None)
@given(changes=mutations, cut=st.integers(0, 400))
def test_mutated_joint_states_decode_or_raise_cdr_error(changes, cut):
    raw = _mutate(VALID_STATE, changes)
    _check_state(raw)
    _check_state(raw[:len(raw) - cut % len(raw)])
    LIVE.decode(VALID_STATE)             # and a valid message after any of them decodes right
    assert LIVE.names == NAMES and LIVE.position.tolist() == [0.1 * i for i in range(len(NAMES))]


@settings(max_examples=400, deadline=None)
@given(changes=mutations, cut=st.integers(0, 400))
def test_mutated_commands_decode_or_raise_cdr_error(changes, cut):
    raw = _mutate(VALID_COMMAND, changes)
    _check_command(raw)
    _check_command(raw[:len(raw) - cut % len(raw)])


@settings(max_examples=300, deadline=None)
@given(raw=st.binary(max_size=300), prefix=st.sampled_from([b'', b'\x00\x01\x00\x00']))
def test_random_bytes_decode_or_raise_cdr_error(raw, prefix):
    _check_state(prefix + raw)
    _check_command(prefix + raw)
