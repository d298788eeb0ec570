"""ros.loop.transport without a ROS context: both paths on a scripted node (its publishers record what
they are given), the same state read alike, the same command published, what is counted and logged."""
import json
import types

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.models import HOME_Q, JOINT_NAMES
from sit_controller.ros.loop import cdr
from sit_controller.ros.loop.transport import MIN_CHECK_PERIOD_S, TRANSPORTS
from sit_controller.ros.qos import CONTROLLER_QOS

from ros_helpers import joint_state

N = len(JOINT_NAMES)
U_NM = np.linspace(-1.5, 1.5, N)


class ScriptedPublisher:
    """Keeps every message it is given."""

    def __init__(self, topic: str):
        self.topic, self.published = topic, []

    def publish(self, message) -> None:
        self.published.append(message)


class ScriptedNode:
    """The node calls a Transport makes outside start(): publishers, a subscription and a timer."""

    def __init__(self):
        self.publishers: dict[str, ScriptedPublisher] = {}

    def create_publisher(self, msg_type, topic, qos):
        return self.publishers.setdefault(topic, ScriptedPublisher(topic))

    def create_subscription(self, msg_type, topic, callback, qos, **kwargs):
        return types.SimpleNamespace(topic=topic, get_publisher_count=lambda: 0)

    def create_timer(self, period_s, callback):
        return types.SimpleNamespace(period_s=period_s)


class ScriptedBag:
    """The node's ControllerLog as the transport calls it: what goes out, by role."""

    def __init__(self):
        self.commands, self.rows = [], []

    def command(self, message) -> None:
        self.commands.append(message)

    def telemetry(self, row) -> None:
        self.rows.append(row)


def transport(executor: str, bag=None):
    """(the transport of `executor` on a scripted node, the node)."""
    node = ScriptedNode()
    return TRANSPORTS[executor](node, STATE_TOPIC, COMMAND_TOPIC, N, CONTROLLER_QOS, bag), node


def published_efforts(message) -> list[float]:
    """The efforts of a published command: serialized bytes (fast path) or a message (stock path)."""
    data = cdr.float64_array_data(message) if isinstance(message, bytes) else message.data
    return [float(v) for v in data]


@pytest.mark.parametrize('executor', sorted(TRANSPORTS))
def test_a_command_is_published_on_the_command_topic_as_its_efforts(executor):
    path, node = transport(executor)
    path.publish_command(U_NM)
    published = node.publishers[COMMAND_TOPIC].published
    assert len(published) == 1 and published_efforts(published[0]) == U_NM.tolist()
    assert path.commands_published == 1


@pytest.mark.parametrize('executor', sorted(TRANSPORTS))
def test_a_zero_command_is_published_but_not_counted_as_the_laws(executor):
    path, node = transport(executor)
    path.publish_command(U_NM)
    path.publish_zero()
    assert published_efforts(node.publishers[COMMAND_TOPIC].published[-1]) == [0.0] * N
    assert path.commands_published == 1


def test_the_fast_path_logs_the_bytes_it_published():
    bag = ScriptedBag()
    path, node = transport('fast', bag)
    path.publish_command(U_NM)
    path.publish_zero()
    assert bag.commands == node.publishers[COMMAND_TOPIC].published


def test_the_stock_path_logs_the_command_it_published():
    bag = ScriptedBag()
    path, _ = transport('stock', bag)
    path.publish_command(U_NM)
    assert [float(v) for v in bag.commands[0]] == U_NM.tolist()


def test_the_stock_path_publishes_messages_rclpy_serializes():
    path, node = transport('stock')
    path.publish_command(U_NM)
    raw = serialize_message(node.publishers[COMMAND_TOPIC].published[0])
    assert list(deserialize_message(raw, Float64MultiArray).data) == U_NM.tolist()


def test_both_paths_read_a_state_alike():
    raw = serialize_message(joint_state(12.345, HOME_Q, np.full(N, 0.25)))
    fast, stock = (transport(executor)[0].contents(raw) for executor in ('fast', 'stock'))
    for got in (fast, stock):
        names, stamp_s, position, velocity = got
        assert list(names) == list(JOINT_NAMES) and stamp_s == pytest.approx(12.345, abs=1e-9)
        assert list(position) == list(HOME_Q) and list(velocity) == [0.25] * N


@pytest.mark.parametrize('executor', sorted(TRANSPORTS))
def test_bytes_that_are_no_joint_state_are_a_cdr_error(executor):
    with pytest.raises(cdr.CdrError):
        transport(executor)[0].contents(b'\x00\x01\x00\x00not a JointState')


def test_deliver_times_the_node_path_of_the_ticks_that_commanded():
    path, _ = transport('stock')
    commanding = iter([True, False, True])
    path.start(lambda raw: path.publish_command(U_NM) if next(commanding) else path.publish_zero(),
               lambda: None, lambda: 0.02)
    for _ in range(3):
        path.deliver(b'')
    assert path.node_path.count == path.node_tick.count == 2
    assert np.all(path.node_path.values() <= path.node_tick.values())


def test_the_stale_check_period_is_the_nodes_above_a_floor():
    path, _ = transport('stock')
    path.start(lambda raw: None, lambda: None, lambda: 0.02)
    assert path.check_period_s() == 0.02
    path.start(lambda raw: None, lambda: None, lambda: 0.0)
    assert path.check_period_s() == MIN_CHECK_PERIOD_S


def test_results_hold_the_counters_with_no_timing_before_a_command(tmp_path):
    path, _ = transport('fast')
    path.write_results(str(tmp_path / 'node.json'), {'ticks': 3})
    result = json.loads((tmp_path / 'node.json').read_text())
    assert result['executor'] == 'fast' and result['counts'] == {'ticks': 3}
    assert result['node_path_us'] is None and result['node_tick_us'] is None


def test_no_results_path_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    transport('fast')[0].write_results('', {'ticks': 3})
    assert list(tmp_path.iterdir()) == []

