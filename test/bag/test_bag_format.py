"""Bag format without a ROS graph: metadata.yaml against rosbag2's version-9 layout, the MCAP read
back with the mcap library's own reader and decoder, the non-blocking writer, crash repair."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from sit_controller.bag.msgdefs import DELIMITER, full_message_definition, interface_file
from sit_controller.bag.qos import qos_from_dict, qos_to_dict
from sit_controller.bag.reader import BagError, BagReader
from sit_controller.bag.repair import repair
from sit_controller.bag.writer import BagWriter, TopicSpec

QOS = (qos_to_dict(QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)),)
T0_NS = 1_700_000_000_000_000_000


def _write_bag(bag_dir: Path, n: int = 300, **kwargs) -> BagWriter:
    writer = BagWriter(bag_dir, [TopicSpec('/joint_states', 'sensor_msgs/msg/JointState', QOS),
                                 TopicSpec('/note', 'std_msgs/msg/String', QOS)],
                       custom_data={'purpose': 'test'}, **kwargs)
    state = JointState(name=[f'j{i}' for i in range(7)])
    for k in range(n):
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
        state.position = [float(k)] * 7
        assert writer.write('/joint_states', serialize_message(state), T0_NS + k * 1_000_000)
        if k % 100 == 0:
            writer.write('/note', serialize_message(String(data=f'tick {k}')), T0_NS + k * 1_000_000)
    return writer


def test_metadata_yaml_field_by_field(tmp_path):
    _write_bag(tmp_path / 'run').close()
    document = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())
    assert list(document) == ['rosbag2_bagfile_information']
    info = document['rosbag2_bagfile_information']
    assert list(info) == ['version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
                          'topics_with_message_count', 'compression_format', 'compression_mode',
                          'relative_file_paths', 'files', 'custom_data', 'ros_distro']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['duration'] == {'nanoseconds': 299_000_000}
    assert info['starting_time'] == {'nanoseconds_since_epoch': T0_NS}
    assert info['message_count'] == 303
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['relative_file_paths'] == ['run_0.mcap']
    assert info['files'] == [{'path': 'run_0.mcap', 'starting_time': {'nanoseconds_since_epoch': T0_NS},
                              'duration': {'nanoseconds': 299_000_000}, 'message_count': 303}]
    assert info['custom_data'] == {'purpose': 'test'}
    assert info['ros_distro'] == 'jazzy'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {name: t['message_count'] for name, t in topics.items()} == {'/joint_states': 300, '/note': 3}
    meta = topics['/joint_states']['topic_metadata']
    assert list(meta) == ['name', 'type', 'serialization_format', 'offered_qos_profiles', 'type_description_hash']
    assert meta['type'] == 'sensor_msgs/msg/JointState' and meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'].startswith('RIHS01_') and len(meta['type_description_hash']) == 71
    profiles = meta['offered_qos_profiles']
    assert isinstance(profiles, list) and len(profiles) == 1             # version 9: a YAML list, not a string
    assert list(profiles[0]) == ['history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
                                 'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions']
    assert profiles[0]['history'] == 'keep_last' and profiles[0]['reliability'] == 'reliable'
    assert profiles[0]['deadline'] == {'sec': 0, 'nsec': 0}
    assert qos_from_dict(profiles[0]).reliability == ReliabilityPolicy.RELIABLE
    assert '&id' not in (tmp_path / 'run' / 'metadata.yaml').read_text()   # no YAML aliases


def test_mcap_reads_back_with_the_mcap_library(tmp_path):
    writer = _write_bag(tmp_path / 'run', n=2000, max_chunk_age_s=0.0)   # every drain closes a chunk
    writer.close()
    with open(tmp_path / 'run' / 'run_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == 'ros2'
        assert summary.statistics.message_count == 2020
        assert summary.statistics.chunk_count >= 1
        assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            assert schema.data.decode() == full_message_definition(schema.name)
            assert yaml.safe_load(channel.metadata['offered_qos_profiles'])[0]['reliability'] == 'reliable'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        last = {}
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert message.log_time >= last.get(channel.topic, 0)
            last[channel.topic] = message.log_time
            if channel.topic == '/joint_states':
                assert list(decoded.name) == [f'j{i}' for i in range(7)]
        assert {m.name for m in reader.iter_metadata()} >= {'rosbag2'}


def test_message_definition_is_concatenated_like_rosbag2():
    text = full_message_definition('sensor_msgs/msg/JointState')
    own = interface_file('sensor_msgs/msg/JointState', '.msg').read_text()
    header = interface_file('std_msgs/msg/Header', '.msg').read_text()
    time_msg = interface_file('builtin_interfaces/msg/Time', '.msg').read_text()
    assert text == (own + '\n' + DELIMITER + 'MSG: std_msgs/Header\n' + header
                    + '\n' + DELIMITER + 'MSG: builtin_interfaces/Time\n' + time_msg)
    assert DELIMITER == '=' * 80 + '\n'


def test_a_full_queue_counts_its_drops_into_the_metadata(tmp_path):
    writer = BagWriter(tmp_path / 'run', [TopicSpec('/note', 'std_msgs/msg/String', QOS)],
                       queue_capacity=10, drain_period_s=5.0)
    data = serialize_message(String(data='x'))
    accepted = [writer.write('/note', data, T0_NS + k) for k in range(100)]
    assert accepted.count(True) == 10 and writer.dropped == 90 and writer.dropped_by_topic['/note'] == 90
    metadata = writer.close()
    assert metadata['message_count'] == 10
    assert metadata['custom_data']['sit_controller.dropped_messages'] == '90'


def test_progress_says_what_a_crash_now_would_keep(tmp_path):
    """progress() = (queued, written, on disk): queued until the writer thread drains, on disk once
    the chunk is closed and synced (the diagnostics' log_messages_*)."""
    data = serialize_message(String(data='x'))
    held = BagWriter(tmp_path / 'held', [TopicSpec('/note', 'std_msgs/msg/String', QOS)], drain_period_s=30.0)
    for k in range(5):
        held.write('/note', data, T0_NS + k)
    assert held.progress() == (5, 0, 0)
    held.close()
    quick = BagWriter(tmp_path / 'quick', [TopicSpec('/note', 'std_msgs/msg/String', QOS)],
                      drain_period_s=0.01, max_chunk_age_s=0.05)
    for k in range(5):
        quick.write('/note', data, T0_NS + k)
    deadline = time.monotonic() + 30.0
    while quick.progress() != (0, 5, 5):
        assert time.monotonic() < deadline, quick.progress()
        time.sleep(0.01)
    with quick._lock:                  # the writer thread busy in the MCAP writer (a slow fsync): not waited for
        assert quick.progress() == (0, 5, 5)
    quick.close()


def test_unreadable_bags_say_why(tmp_path):
    with pytest.raises(BagError, match='no such bag'):
        BagReader(tmp_path / 'missing')
    writer = _write_bag(tmp_path / 'run')
    writer.close()
    mcap_path = tmp_path / 'run' / 'run_0.mcap'
    mcap_path.write_bytes(mcap_path.read_bytes()[:-200])
    with pytest.raises(BagError, match='sit-bag-repair'):
        BagReader(tmp_path / 'run')


_KILLED_WRITER = '''
import sys, time
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from sit_controller.bag.writer import BagWriter, TopicSpec
writer = BagWriter(sys.argv[1], [TopicSpec('/count', 'std_msgs/msg/String')], custom_data={'run': 'killed'})
k, first_ns, told = 0, time.time_ns(), False
while True:
    writer.write('/count', serialize_message(String(data=str(k))), time.time_ns())
    k += 1
    if k == 200:
        print('writing', flush=True)
    if not told and time.time_ns() - first_ns >= 2_000_000_000:
        told = print('written for 2 s', flush=True) or True
    time.sleep(0.001)
'''


def test_sigkill_then_repair_keeps_everything_older_than_one_second(tmp_path):
    bag = tmp_path / 'killed'
    proc = subprocess.Popen([sys.executable, '-c', _KILLED_WRITER, str(bag)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'writing'
        assert proc.stdout.readline().strip() == 'written for 2 s'     # the writer says when, no sleep here
        kill_ns = time.time_ns()
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert not (bag / 'metadata.yaml').exists()
    report = repair(bag)
    assert report['repaired']
    reader = BagReader(bag)
    values = [(m.log_time_ns, int(msg.data)) for m, msg in reader.decoded()]
    assert [v for _, v in values] == list(range(len(values)))          # a gap-free prefix
    assert values[-1][0] >= kill_ns - 1_000_000_000                      # lost at most the last second
    assert reader.message_count == len(values) == reader.metadata['message_count']
    assert reader.custom_data['run'] == 'killed' and 'sit_controller.repaired' in reader.custom_data
    with open(bag / 'killed_0.mcap', 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == len(values)
    assert repair(bag)['repaired'] is False
