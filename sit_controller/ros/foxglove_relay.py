"""`sit-foxglove` (`ros2 run sit_controller foxglove_relay`): the controller's topics live in Foxglove
or Lichtblick through a Foxglove WebSocket server (the Foxglove SDK), without a C++ bridge.

Relays, as the serialized CDR received (no Python decode), each with its ros2msg schema (the text
rosbag2 writes into MCAP, bag.msgdefs):

    role         type                                  default topic                  default cap
    state        sensor_msgs/msg/JointState            /franka/joint_states           100 Hz
    command      std_msgs/msg/Float64MultiArray        /effort_controller/commands    100 Hz
    telemetry    std_msgs/msg/Float64MultiArray        <controller>/telemetry         100 Hz
    diagnostics  diagnostic_msgs/msg/DiagnosticArray   /diagnostics                   every message
    parameters   std_msgs/msg/String                   <controller>/parameters        every message

so the shipped layout (config/foxglove/sit_controller.json) works as on a bag. A capped topic is
subscribed best effort, keep last 1 (the publisher waits for no acknowledgement from the relay)
and taken `cap` times a second (sent while a client subscribes): the browser gets the latest
message of each period, the 1 kHz loop's publishers do no more work than for any other best-effort
reader, and the relay's Python runs `cap` times a second, not 1000. Uncapped topics are delivered as they come;
the parameters topic is transient local, and
its last message is sent again to each new client subscription (the node publishes it on start
and on change only). Bound to 127.0.0.1 unless --host says otherwise.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import threading
import time

import foxglove
import foxglove.websocket
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from sit_controller.bag.msgdefs import full_message_definition
from sit_controller.contract.topics import DIAGNOSTICS_TOPIC
from sit_controller.ros.loop import rt
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS
from sit_controller.ros.qos import CAPPED_QOS, PARAMETERS_QOS, ROBOT_QOS

NODE_NAME = 'foxglove_relay'
DEFAULT_PORT = 8765
DEFAULT_CAP_HZ = 100.0        # on the 1 kHz topics (state, command, telemetry)
_WIRING = {spec.name: spec.default for spec in CONTROLLER_NODE_PARAMETERS}
EVERY_QOS = ROBOT_QOS            # every message: reliable, keep last 10
LATCHED_QOS = PARAMETERS_QOS     # the latched parameter document: transient local


@dataclasses.dataclass(frozen=True)
class Role:
    """A relayed role: its message type (class and 'pkg/msg/Type'), default cap (0: every message), latched."""

    msg_class: type
    type_name: str
    default_cap_hz: float
    latched: bool = False


ROLES = {
    'state': Role(JointState, 'sensor_msgs/msg/JointState', DEFAULT_CAP_HZ),
    'command': Role(Float64MultiArray, 'std_msgs/msg/Float64MultiArray', DEFAULT_CAP_HZ),
    'telemetry': Role(Float64MultiArray, 'std_msgs/msg/Float64MultiArray', DEFAULT_CAP_HZ),
    'diagnostics': Role(DiagnosticArray, 'diagnostic_msgs/msg/DiagnosticArray', 0.0),
    'parameters': Role(String, 'std_msgs/msg/String', 0.0, latched=True),
}


def role_topics(state_topic: str, command_topic: str, controller: str) -> dict[str, str]:
    """role -> topic, the controller's own topics under its fully qualified name."""
    base = controller.rstrip('/')
    return {'state': state_topic, 'command': command_topic, 'telemetry': f'{base}/telemetry',
            'diagnostics': DIAGNOSTICS_TOPIC, 'parameters': f'{base}/parameters'}


def parse_rate_caps(items: list[str], topics: dict[str, str]) -> dict[str, float]:
    """topic -> cap (Hz, 0: every message): the roles' defaults, then each `TOPIC=HZ` (a topic or a role name)."""
    caps = {topic: ROLES[role].default_cap_hz for role, topic in topics.items()}
    for item in items:
        name, _, text = item.partition('=')
        topic = topics.get(name, name)
        try:
            hz = float(text)
        except ValueError:
            hz = -1.0
        capped = [t for role, t in topics.items() if not ROLES[role].latched]
        if topic not in capped or not hz >= 0.0:
            raise ValueError(f"--max-rate-hz {item!r}: allowed TOPIC=HZ with TOPIC one of "
                             f"{', '.join(capped)} (or a role: {', '.join(r for r in topics if not ROLES[r].latched)}) "
                             "and HZ >= 0 (0: every message); the parameters topic is sent whole (it changes "
                             "only on a parameter set)")
        caps[topic] = hz
    return caps


def schema(type_name: str) -> foxglove.Schema:
    """The channel schema: encoding ros2msg, the concatenated .msg definitions."""
    return foxglove.Schema(name=type_name, encoding='ros2msg', data=full_message_definition(type_name).encode())


class _Resend(foxglove.websocket.ServerListener):
    """Server listener: a new subscription of a latched channel gets its last message again."""

    def __init__(self):
        self.last: dict[int, bytes] = {}          # channel id -> last serialized message
        self.channels: dict[int, foxglove.Channel] = {}
        self.lock = threading.Lock()

    def on_subscribe(self, client, channel) -> None:
        with self.lock:
            data = self.last.get(channel.id)
        if data is not None:          # the subscription is in place: the new client gets it (the others again)
            self.channels[channel.id].log(data)


class FoxgloveRelay(Node):
    """ROS subscriptions (raw) -> Foxglove channels (cdr); `server` is the WebSocket server."""

    def __init__(self, topics: dict[str, str], caps_hz: dict[str, float], host: str, port: int):
        super().__init__(NODE_NAME)
        self.foxglove_context = foxglove.Context()
        self._resend = _Resend()
        for role_name, topic in topics.items():
            role = ROLES[role_name]
            channel = foxglove.Channel(topic, schema=schema(role.type_name), message_encoding='cdr',
                                       context=self.foxglove_context)
            cap_hz = caps_hz[topic]
            if cap_hz > 0.0:
                subscription = self.create_subscription(role.msg_class, topic, lambda _: None, CAPPED_QOS,
                                                        raw=True, callback_group=rt.DedicatedGroup())
                taker = rt.RawSubscriptionWaiter(subscription, self.context)
                self.create_timer(1.0 / cap_hz, lambda c=channel, t=taker: self._take(c, t))
            elif role.latched:
                self._resend.channels[channel.id()] = channel
                self.create_subscription(role.msg_class, topic, lambda data, c=channel: self._latch(c, data),
                                         LATCHED_QOS, raw=True)
            else:
                self.create_subscription(role.msg_class, topic, lambda data, c=channel: c.log(data), EVERY_QOS,
                                         raw=True)
        self.server = foxglove.start_server(name='sit_controller', host=host, port=port,
                                            server_listener=self._resend, context=self.foxglove_context)
        self.get_logger().info(f'Foxglove WebSocket server on ws://{host}:{self.server.port}, relaying '
                               + ', '.join(f'{t} ({f"{caps_hz[t]:g} Hz" if caps_hz[t] else "every message"})'
                                           for t in topics.values()))

    @staticmethod
    def _take(channel: foxglove.Channel, taker: rt.RawSubscriptionWaiter) -> None:
        data = taker.take()
        if data is not None and channel.has_sinks():
            channel.log(data, log_time=time.time_ns())

    def _latch(self, channel: foxglove.Channel, data: bytes) -> None:
        with self._resend.lock:
            self._resend.last[channel.id()] = data
        channel.log(data)

    def close(self) -> None:
        """Stop the WebSocket server."""
        self.server.stop()


def main(args: list[str] | None = None) -> int:
    """sit-foxglove: relay the topics to Foxglove until SIGINT / SIGTERM; returns the exit code."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog='sit-foxglove', description=__doc__.split('\n\n')[0])
    parser.add_argument('--host', default='127.0.0.1', help='address to bind (default 127.0.0.1: this machine only)')
    parser.add_argument('--port', type=int, default=DEFAULT_PORT, help=f'TCP port (default {DEFAULT_PORT}; 0: any)')
    parser.add_argument('--state-topic', default=_WIRING['state_topic'])
    parser.add_argument('--command-topic', default=_WIRING['command_topic'])
    parser.add_argument('--controller', default='/sit_controller',
                        help="the controller node's fully qualified name (its telemetry and parameters topics)")
    parser.add_argument('--max-rate-hz', action='append', default=[], metavar='TOPIC=HZ',
                        help=f'cap of a topic (or role) for the browser; default {DEFAULT_CAP_HZ:g} Hz on state, '
                             'command and telemetry, every message on diagnostics and parameters; 0: every message')
    options = parser.parse_args(remove_ros_args(argv)[1:])
    topics = role_topics(options.state_topic, options.command_topic, options.controller)
    try:
        caps = parse_rate_caps(options.max_rate_hz, topics)
    except ValueError as err:
        parser.error(str(err))
    rclpy.init(args=argv)
    relay = None
    try:
        relay = FoxgloveRelay(topics, caps, options.host, options.port)
        executor = SingleThreadedExecutor()
        executor.add_node(relay)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if relay is not None:
            relay.close()
            relay.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
