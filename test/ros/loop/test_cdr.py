"""The hand-written CDR codecs agree with rclpy's serializer, byte for byte where they write."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.models import JOINT_NAMES
from sit_controller.ros.loop import cdr, telemetry

NAMES = list(JOINT_NAMES)


@pytest.mark.parametrize('frame_id,names,n_effort', [('', NAMES, 7), ('base', ['a', 'bc', 'def'], 0),
                                                      ('xyz1', ['left_fr3_joint1'] * 2, 1)])
def test_joint_state_decoder_matches_rclpy(frame_id, names, n_effort):
    rng = np.random.default_rng(0)
    msg = JointState(name=names, position=rng.normal(size=len(names)).tolist(),
                     velocity=rng.normal(size=len(names)).tolist(), effort=rng.normal(size=n_effort).tolist())
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    decoder = cdr.JointStateDecoder()
    for k in range(3):                 # rclpy leaves padding bytes undefined: the names may be re-parsed
        msg.position[0] = float(k)
        decoder.decode(bytes(serialize_message(msg)))
        assert (decoder.sec, decoder.nanosec) == (12, 345) and decoder.names == names
        assert decoder.position.tolist() == list(msg.position)
        assert decoder.velocity.tolist() == list(msg.velocity) and decoder.effort.tolist() == list(msg.effort)
    msg.name = list(reversed(names))
    decoder.decode(bytes(serialize_message(msg)))
    assert decoder.names == list(reversed(names))


def test_names_are_parsed_only_when_their_bytes_change():
    encoder = cdr.JointStateEncoder(NAMES)
    decoder = cdr.JointStateDecoder()
    for k in range(5):
        encoder.position[0] = k
        decoder.decode(encoder.to_bytes())
        assert decoder.position[0] == k and decoder.names == NAMES
    assert decoder.names_parsed == 1


def test_same_length_with_other_counts_is_decoded_by_its_own_layout():
    """7/7/0 and 7/0/7 doubles have the same length and names: the cached layout must not be reused."""
    decoder = cdr.JointStateDecoder()
    for position, velocity, effort in (([1.0] * 7, [2.0] * 7, []), ([1.0] * 7, [], [3.0] * 7),
                                       ([1.0] * 7, [2.0] * 7, []), ([4.0] * 7, [5.0] * 7, [])):
        raw = bytes(serialize_message(JointState(name=NAMES, position=position, velocity=velocity, effort=effort)))
        decoder.decode(raw)
        assert (decoder.position.tolist(), decoder.velocity.tolist(), decoder.effort.tolist()) == \
            (position, velocity, effort)


def test_truncated_joint_state_is_an_error():
    raw = bytes(serialize_message(JointState(name=NAMES, position=[0.0] * len(NAMES), velocity=[0.0] * len(NAMES))))
    with pytest.raises(cdr.CdrError):
        cdr.JointStateDecoder().decode(raw[:-9])


def test_encoders_round_trip_through_rclpy():
    encoder = cdr.JointStateEncoder(NAMES)
    encoder.position[:] = np.arange(7) * 0.5
    encoder.velocity[:] = -np.arange(7)
    encoder.effort[:] = 3.25
    encoder.set_stamp(7, 999_000_000)
    msg = deserialize_message(encoder.to_bytes(), JointState)
    assert list(msg.name) == NAMES and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 999_000_000)
    assert list(msg.position) == (np.arange(7) * 0.5).tolist() and list(msg.effort) == [3.25] * 7
    assert list(msg.velocity) == (-np.arange(7.0)).tolist()

    command = cdr.Float64ArrayEncoder(7)
    command.data[:] = np.linspace(-1, 1, 7)
    reference = bytes(serialize_message(Float64MultiArray(data=np.linspace(-1, 1, 7).tolist())))
    assert len(command.to_bytes()) == len(reference)          # padding bytes are undefined: compare values
    assert list(deserialize_message(command.to_bytes(), Float64MultiArray).data) == np.linspace(-1, 1, 7).tolist()
    assert cdr.float64_array_data(command.to_bytes()).tolist() == np.linspace(-1, 1, 7).tolist()

    tele = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())
    tele.data[:] = np.arange(telemetry.SIZE)
    decoded = deserialize_message(tele.to_bytes(), Float64MultiArray)
    assert list(decoded.data) == list(range(telemetry.SIZE))
    assert [(d.label, d.size, d.stride) for d in decoded.layout.dim] == telemetry.layout_dims()
    assert cdr.float64_array_data(tele.to_bytes()).tolist() == list(range(telemetry.SIZE))

    clock = deserialize_message(cdr.ClockEncoder().encode(3, 4), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (3, 4)


def test_telemetry_layout_is_a_standard_multiarray_layout_that_locates_every_block():
    """std_msgs/MultiArrayLayout: dim[i].stride = dim[i].size * dim[i+1].stride (the last: its size),
    data_offset elements before the data; our one dimension's label names the blocks in order."""
    tele = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())
    tele.data[:] = np.arange(telemetry.SIZE)
    decoded = deserialize_message(tele.to_bytes(), Float64MultiArray)
    dims, offset = decoded.layout.dim, decoded.layout.data_offset
    assert all(d.stride == d.size * (dims[i + 1].stride if i + 1 < len(dims) else 1) for i, d in enumerate(dims))
    assert offset + dims[0].stride == len(decoded.data)
    start = offset
    for name, width in telemetry.blocks_of_label(dims[0].label):
        assert list(decoded.data[start:start + width]) == list(range(telemetry.SIZE))[telemetry.SLICES[name]]
        start += width
    assert start == len(decoded.data)
