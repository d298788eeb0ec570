"""Malformed serialized JointStates (truncated at many lengths, bytes mutated) published as raw bytes
by a second process on the state topic, against the running controller on both executors: the node
stays up, counts each one (as malformed, or as the bad state rclpy's deserializer makes of it),
answers none of them while armed (the forwarder holds the last command),
and every command it sends is finite."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from sit_controller.ros.loop import cdr, telemetry

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, JOINTS, TELEMETRY, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sit_controller.ros.controller_node'
Q = list(HOME_Q)
Q[1] += 0.005


def serialized_state(stamp_s: float) -> bytes:
    msg = JointState(name=list(JOINTS), position=Q, velocity=[0.0] * len(JOINTS), effort=[0.0] * len(JOINTS))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(stamp_s * 1e9), 1_000_000_000)
    return bytes(serialize_message(msg))


def malformed(valid: bytes) -> list[bytes]:
    """Truncations (the 24-byte prefix that crashed the node among them) and mutations the decoder
    refuses: each must be counted as malformed. Fast DDS pads a payload to a multiple of 4 bytes with
    zeros (and drops an empty one), so the cuts are at multiples of 4: what the node receives is the cut."""
    cuts = [valid[:n] for n in (4, 12, 20, 24, 28, 40, 100, len(valid) - 8, len(valid) - 4)]
    decoder = cdr.JointStateDecoder()
    decoder.decode(valid)
    velocity_count_at = valid.rindex((7).to_bytes(4, 'little'), 0, decoder.data_offsets[1])
    mutated = []      # frame_id length, name count, first name's length, velocity count, encapsulation
    for position, value in ((13, 0xFF), (20, 0x7F), (24, 0xFF), (velocity_count_at + 3, 0x40), (1, 0)):
        raw = bytearray(valid)
        raw[position] = value
        mutated.append(bytes(raw))
    bad = cuts + mutated
    for raw in bad:
        with pytest.raises(cdr.CdrError):
            cdr.JointStateDecoder().decode(raw)
    return bad


def ignored(status: dict) -> int:
    """States ignored for any reason (each bad one must land in exactly one counter)."""
    return sum(int(v) for k, v in status.items() if k.startswith('invalid_') or k == 'not_newer')


@pytest.mark.parametrize('executor', ['fast', 'stock'])
def test_malformed_states_are_counted_by_a_node_that_stays_up(ros_domain, executor):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    rows = probe.collect(Float64MultiArray, TELEMETRY)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    pub = probe.publisher(JointState, STATE_TOPIC)
    node = start(MODULE, ['--params-file', str(CONTROLLER_PARAMS), '-p', f'executor:={executor}',
                          '-p', 'reference.type:=hold', '-p', 'tbg.T_s:=[0.05]', '-p', 'state_timeout_s:=5.0',
                          '-p', 'diagnostics_period_s:=0.1'], 'controller')
    status = lambda: diagnostics_values(diagnostics, 'sit_controller')
    # matched both ways (discovery is one-sided for a while: a lone state sent before is lost)
    assert wait_for(lambda: pub.get_subscription_count() >= 1 and int(status().get('state_publishers', 0)) >= 1), \
        node.log()
    answered = lambda t: any(abs(telemetry.unpack(r.data)['t_s'] - t) < 1e-7 for r in rows)
    t = 1.0
    good = 0

    def send_good():
        nonlocal t, good
        t += 0.001
        good += 1
        pub.publish(serialized_state(t))
        assert wait_for(lambda: answered(t)), node.log()

    for _ in range(10):
        send_good()
    bad = malformed(serialized_state(t + 0.0005))
    for k, raw in enumerate(bad, start=1):
        pub.publish(raw)
        assert wait_for(lambda k=k: ignored(status()) == k), str((k, status(), node.log()))
        assert node.proc.poll() is None, node.log()
        send_good()
    assert node.proc.poll() is None and 'Traceback' not in node.log()
    assert len(commands) == good                       # none of the malformed ones was answered
    assert all(math.isfinite(v) for c in commands for v in c.data)
    assert status()['armed'] == 'True' and 'state ignored (malformed)' in node.log()
    # the fast path's decoder refuses every one; rclpy's (stock) lets a few through as a state with
    # garbage in it, which the state check then ignores for that (e.g. missing_joints)
    malformed_count = int(status()['invalid_malformed'])
    assert malformed_count == len(bad) if executor == 'fast' else 0 < malformed_count < len(bad)
