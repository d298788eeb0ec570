"""Bags on a live ROS graph: a recorded closed loop (bridge + controller, lockstep) read back with the
mcap library, offline replay exactness, sit-plot, sit-replay timing, SIGINT / SIGTERM finalization."""
from __future__ import annotations

import signal
import sys
import time

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from sit_controller import processes
from sit_controller.bag.reader import BagReader
from sit_controller.bag.writer import BagWriter, TopicSpec
from sit_controller.contract.topics import (
    CLOCK_TOPIC,
    COMMAND_TOPIC,
    DIAGNOSTICS_TOPIC,
    STATE_TOPIC,
    TELEMETRY_TOPIC,
    own_topic,
)
from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.ros.loop.telemetry import SLICES

from ros_helpers import CONTROLLER_PARAMS, diagnostics_values, next_domain_id, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

STATE, COMMAND, TELEMETRY = STATE_TOPIC, COMMAND_TOPIC, own_topic(CONTROLLER_NODE_NAME, TELEMETRY_TOPIC)
DT_S = 0.001                          # the bridge's tick


@pytest.fixture
def cli(tmp_path):
    """start(module, args, domain_id) -> NodeProcess of one of our CLIs; all killed at the end."""
    started = []

    def start(module, args, domain_id):
        name = f'{module.rsplit(".", 1)[-1]}-{len(started)}'
        started.append(processes.NodeProcess(name, [sys.executable, '-m', module, *args],
                                             processes.ros_environment(domain_id), tmp_path / f'{name}.log'))
        return started[-1]

    yield start
    for process in started:
        process.kill()


def _finish(process, signum=signal.SIGINT) -> int:
    process.signal(signum)
    return process.wait(30)


def _recording(probe, topic: str) -> bool:
    return any(info.node_name == 'sit_record' for info in probe.node.get_subscriptions_info_by_topic(topic))


@pytest.fixture
def closed_loop_bag(ros_domain, cli, tmp_path):
    """A recorded lockstep closed loop (8 s sim time: long enough for the recorder to discover every
    publisher while it runs), re-armed once the recorder records all topics."""
    domain_id, start, probe = ros_domain
    bag = tmp_path / 'closed_loop'
    telemetry = probe.collect(Float64MultiArray, TELEMETRY)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    recorder = cli('sit_controller.bag.record', [str(bag), '--topics', STATE, COMMAND, TELEMETRY], domain_id)
    start('sim_bridge.bridge_node', ['-p', 'mode:=lockstep', '-p', 'duration_s:=8.0'], 'bridge')
    assert wait_for(lambda: _recording(probe, STATE), 60.0), 'recorder never subscribed to the state'
    start('sit_controller.ros.controller_node', ['--params-file', str(CONTROLLER_PARAMS), '-p', 'use_sim_time:=true'],
          'controller')
    # the recorder subscribes when it sees each publisher: re-arm once it records all three topics
    assert wait_for(lambda: _recording(probe, COMMAND) and _recording(probe, TELEMETRY), 60.0)
    assert wait_for(lambda: len(telemetry) > 0, 60.0), 'the loop never started'   # armed, states flowing
    armed_for_s = lambda: telemetry[-1].data[SLICES['t_since_arming_s'].start]
    assert wait_for(lambda: armed_for_s() >= 0.3, 60.0)          # the first arming runs 0.3 s (sim time)
    assert probe.call(Trigger, f'/{CONTROLLER_NODE_NAME}/rearm', Trigger.Request()).success
    # the run is over when the bridge says so (its 8000 steps done), not after a quiet second
    assert wait_for(lambda: diagnostics_values(diagnostics, 'sim_bridge').get('finished') == 'True', 300.0)
    # then the answer to the bridge's last state (stamped one tick before its final sim time) has come
    last_state_s = float(diagnostics_values(diagnostics, 'sim_bridge')['sim_time_s']) - DT_S
    assert wait_for(lambda: telemetry[-1].data[SLICES['t_s'].start] >= last_state_s - DT_S / 2, 60.0)
    assert _finish(recorder) == 0
    return bag


def test_the_closed_loop_bag_is_read_by_the_mcap_library_as_by_sit_bag_plot(closed_loop_bag, tmp_path):
    bag = closed_loop_bag
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    expected = {t['topic_metadata']['name']: (t['topic_metadata']['type'], t['message_count'])
                for t in info['topics_with_message_count']}
    assert expected.keys() == {STATE, COMMAND, TELEMETRY}
    assert expected[STATE][0] == 'sensor_msgs/msg/JointState'
    assert expected[COMMAND][0] == expected[TELEMETRY][0] == 'std_msgs/msg/Float64MultiArray'
    counts, last_ns = {name: 0 for name in expected}, 0
    with open(bag / info['relative_file_paths'][0], 'rb') as f:     # the mcap library's own reader
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, _decoded in reader.iter_decoded_messages():
            assert schema.name == expected[channel.topic][0]
            assert message.log_time >= last_ns
            last_ns = message.log_time
            counts[channel.topic] += 1
    assert counts == {name: n for name, (_, n) in expected.items()}
    assert sum(counts.values()) == info['message_count'] and counts[TELEMETRY] > 1000

    # Exact offline replay is checked on the node's own bag (test_bag_node_log.py): an external
    # recorder of the depth-1 (no stale states) state topic can miss samples on a loaded machine.
    from sit_controller.bag.plot import main as plot_main
    assert plot_main([str(bag), '--out', str(tmp_path / 'figures'), '--params-file', str(CONTROLLER_PARAMS)]) == 0
    assert {p.name for p in (tmp_path / 'figures').iterdir()} >= {'errors.png', 'joints.png', 'torques.png'}


def test_replay_republishes_with_recorded_spacing(ros_domain, cli, tmp_path):
    domain_id, _, probe = ros_domain
    spacing_ns, n = 20_000_000, 50
    with BagWriter(tmp_path / 'notes', [TopicSpec('/notes', 'std_msgs/msg/String')]) as writer:
        for k in range(n):
            writer.write('/notes', serialize_message(String(data=str(k))), 1_000_000_000 + k * spacing_ns)
    arrivals = []
    probe.node.create_subscription(String, '/notes', lambda m: arrivals.append((time.monotonic(), int(m.data))), 100)
    player = cli('sit_controller.bag.replay', [str(tmp_path / 'notes'), '--wait-for-subscribers', '20'], domain_id)
    assert player.wait(60) == 0
    assert wait_for(lambda: len(arrivals) == n, 10.0)
    assert [k for _, k in arrivals] == list(range(n))     # all, in order (the pacing: the next test)


IRREGULAR_OFFSETS_NS = [0, 20_000_000, 25_000_000, 200_000_000, 201_000_000, 1_500_000_000]
IRREGULAR_START_NS = 1_000_000_000


def irregular_bag(path) -> BagReader:
    """/notes messages at IRREGULAR_START_NS + IRREGULAR_OFFSETS_NS (log time)."""
    with BagWriter(path, [TopicSpec('/notes', 'std_msgs/msg/String')]) as writer:
        for k, offset in enumerate(IRREGULAR_OFFSETS_NS):
            writer.write('/notes', serialize_message(String(data=str(k))), IRREGULAR_START_NS + offset)
    return BagReader(path)


def play_on_a_fake_clock(monkeypatch, reader: BagReader, **play_kwargs) -> tuple[dict, list]:
    """replay.play on replay's own clock faked (sleep advances it, from 100 s): (its counts, the
    (topic, wall time s, /clock stamp ns or None) of every /notes and /clock message, in order)."""
    import rclpy
    from rclpy.publisher import Publisher

    from sit_controller.bag import replay

    class FakeTime:
        now_s = 100.0

        @classmethod
        def monotonic(cls) -> float:
            return cls.now_s

        @classmethod
        def sleep(cls, seconds: float) -> None:
            cls.now_s += seconds

    events = []
    monkeypatch.setattr(replay, 'time', FakeTime)
    real_publish = Publisher.publish

    def publish(self, message):       # the bag's topics on the fake clock (rclpy's own, e.g. parameter events, go out)
        if self.topic_name == '/notes':
            events.append(('/notes', FakeTime.now_s, None))
        elif self.topic_name == CLOCK_TOPIC:
            events.append((CLOCK_TOPIC, FakeTime.now_s, message.clock.sec * 1_000_000_000 + message.clock.nanosec))
        else:
            real_publish(self, message)
    monkeypatch.setattr(Publisher, 'publish', publish)
    rclpy.init(domain_id=next_domain_id())
    try:
        counts = replay.play(reader, **play_kwargs)
    finally:
        rclpy.shutdown()
    return counts, events


def test_replay_publishes_each_message_at_its_recorded_offset_over_the_rate(tmp_path, monkeypatch):
    """The pacing on replay's own clock (a fake one that sleep advances): message k goes out at
    start + (log_k - log_0) / rate, whatever the machine's speed; irregular gaps stay irregular."""
    counts, events = play_on_a_fake_clock(monkeypatch, irregular_bag(tmp_path / 'irregular'), rate=2.0)
    assert counts == {'/notes': len(IRREGULAR_OFFSETS_NS)}
    assert [t for _, t, _ in events] == pytest.approx([100.0 + offset * 1e-9 / 2.0 for offset in IRREGULAR_OFFSETS_NS],
                                                      abs=1e-9)


def _clock_events(monkeypatch, path):
    """The events of the irregular bag played at rate 2 with --clock 100 on the fake clock."""
    _, events = play_on_a_fake_clock(monkeypatch, irregular_bag(path), rate=CLOCK_RATE, clock_hz=CLOCK_HZ)
    notes = [i for i, (topic, _, _) in enumerate(events) if topic == '/notes']
    assert len(notes) == len(IRREGULAR_OFFSETS_NS)
    return events, notes


CLOCK_HZ, CLOCK_RATE = 100.0, 2.0


def test_replay_clock_gives_each_messages_log_time_just_before_it(tmp_path, monkeypatch):
    """--clock HZ: /clock with a message's log time just before it."""
    events, notes = _clock_events(monkeypatch, tmp_path / 'irregular')
    for i, offset in zip(notes, IRREGULAR_OFFSETS_NS, strict=True):
        assert events[i - 1][0] == CLOCK_TOPIC and events[i - 1][2] == IRREGULAR_START_NS + offset


def test_replay_clock_gives_the_mapped_bag_time_at_its_rate_between_messages(tmp_path, monkeypatch):
    """--clock HZ: every 1/HZ s of wall time the bag time that wall time maps to (start + elapsed * rate)."""
    events, notes = _clock_events(monkeypatch, tmp_path / 'irregular')
    periodic = [(t, stamp) for i, (topic, t, stamp) in enumerate(events) if topic == CLOCK_TOPIC and i + 1 not in notes]
    assert len(periodic) == pytest.approx(IRREGULAR_OFFSETS_NS[-1] * 1e-9 / CLOCK_RATE * CLOCK_HZ, abs=1)
    for j, (t, stamp) in enumerate(periodic):
        assert t == pytest.approx(100.0 + j / CLOCK_HZ, abs=1e-9)
        assert stamp == pytest.approx(IRREGULAR_START_NS + j / CLOCK_HZ * CLOCK_RATE * 1e9, abs=1)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signal_finalizes_the_recording(ros_domain, cli, tmp_path, signum):
    domain_id, _, probe = ros_domain
    publisher = probe.publisher(String, '/chatter')
    bag = tmp_path / 'chatter'
    recorder = cli('sit_controller.bag.record', [str(bag), '--topics', '/chatter'], domain_id)
    assert wait_for(lambda: publisher.get_subscription_count() > 0, 30.0)
    for k in range(200):
        publisher.publish(String(data=str(k)))
        time.sleep(0.002)
    # all of them in the recorder's reader (reliable: acknowledged); on the signal it takes what its reader holds
    assert publisher.wait_for_all_acked(Duration(seconds=30.0))
    assert _finish(recorder, signum) == 0
    reader = BagReader(bag)
    values = [int(msg.data) for _, msg in reader.decoded()]
    assert values == list(range(200))
    assert reader.metadata['message_count'] == 200 == reader.summaries[0].statistics.message_count
    assert reader.topics['/chatter'].offered_qos_profiles[0]['reliability'] == 'reliable'
