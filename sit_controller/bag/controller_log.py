"""The controller node's bag (parameters `log.enabled`, `log.path`): what it saw, sent and computed.

Topics (names as the node uses them; `<node>` is the node's fully qualified name):
    <state_topic>          sensor_msgs/msg/JointState        each state as received
    <command_topic>        std_msgs/msg/Float64MultiArray    each command as sent (Nm)
    <node>/telemetry       std_msgs/msg/Float64MultiArray    per tick, layout sit_controller.ros.loop.telemetry
                           (t_s, t_since_arming_s, q, dq, e, e_dot, eps, eps_dot, zeta, x_ref, tau, u,
                           |zeta|, omega - |zeta|, a(t), |xi|, flags; layout: one dim labelled with the blocks)
    <node>/parameters      std_msgs/msg/String               all core parameters (ROS params-file
                           YAML), at start and after every accepted change: the message the node
                           publishes on that topic (transient local), `parameters_message`
The bag's custom_data names these roles (ROLE_KEYS), so tools find them without guessing;
`controller_topics` finds them in a bag, `recorded_parameters` reads a parameters message back.

On the control path each call appends serialized bytes to the writer's queue (no disk, no lock
shared with the writer thread's I/O); log time is the caller's clock (the node clock), so the bag's
timeline is the controller's. Under sim time (`sim_time=True`) that clock starts near 0, which every
bag tool shows as 1970 (rosbag2 records so with --use-sim-time too): log time is then the wall clock
when the log was opened plus the node time since, and custom_data `sit_controller.log_time_offset_ns`
holds the shift (log time - node time; 0 on the system clock) for tools that want the node's time
back (`sit-replay --clock`). Header stamps and telemetry keep the node's time. The per-tick calls
take what the node has at hand, cheapest first: the serialized bytes it received or published (the fast path:
enqueue only), a numpy array (command, telemetry: written into a preallocated CDR buffer,
sit_controller.ros.loop.cdr, ~1 us), or a message object (rclpy serialize_message, ~20 us).
"""
from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from sit_controller.bag.qos import RECORDED_DEFAULT_QOS, dump_yaml, qos_to_dict
from sit_controller.bag.reader import BagError, BagReader
from sit_controller.bag.writer import BagWriter, TopicSpec
from sit_controller.core.parameters import SPECS
from sit_controller.core.params_file import CONTROLLER_NODE_NAME, node_parameters, parameters_document, read_yaml
from sit_controller.ros.loop import cdr, telemetry

ROLE_KEYS = {'state': 'sit_controller.state_topic', 'command': 'sit_controller.command_topic',
             'telemetry': 'sit_controller.telemetry_topic', 'parameters': 'sit_controller.parameters_topic'}
LOG_TIME_OFFSET_KEY = 'sit_controller.log_time_offset_ns'


def controller_topics(reader: BagReader) -> dict[str, str]:
    """role -> topic of a controller log: state, telemetry (always; else BagError) and parameters (if
    recorded), from custom_data (ROLE_KEYS), else by type (one JointState topic, .../telemetry, .../parameters)."""
    roles = {role: reader.custom_data[key] for role, key in ROLE_KEYS.items() if key in reader.custom_data}
    if 'state' not in roles:
        states = reader.topics_of_type('sensor_msgs/msg/JointState')
        if len(states) == 1:
            roles['state'] = states[0]
    for role, type_name in (('telemetry', 'std_msgs/msg/Float64MultiArray'), ('parameters', 'std_msgs/msg/String')):
        if role not in roles:
            found = [t for t in reader.topics_of_type(type_name) if t.endswith('/' + role)]
            if found:
                roles[role] = found[0]
    for role in ('state', 'telemetry'):
        if role not in roles or roles[role] not in reader.topics:
            raise BagError(f'{reader.path}: not a controller log: no {role} topic '
                           f'(topics: {", ".join(sorted(reader.topics))})')
    return roles


def core_parameters(document: Any, source: str) -> dict[str, Any]:
    """The core (control law) parameters of the controller's section of a params-file document."""
    flat = node_parameters(document, CONTROLLER_NODE_NAME, source)
    return {name: value for name, value in flat.items() if name in SPECS}


def parameters_file(path: str | Path) -> dict[str, Any]:
    """core_parameters of a ROS parameter file (ConfigError naming the file if it is not one)."""
    return core_parameters(read_yaml(path), str(path))


def recorded_parameters(text: str) -> dict[str, Any]:
    """core_parameters of a recorded parameters message (the inverse of parameters_yaml)."""
    return core_parameters(yaml.safe_load(text), 'recorded parameters')


def parameters_yaml(node_name: str, flat: Mapping[str, Any]) -> str:
    """Flat dotted parameters -> ROS params-file YAML (`node: {ros__parameters: {nested}}`), sorted,
    empty arrays kept (recorded_parameters reads them back exactly)."""
    return dump_yaml(parameters_document(node_name, dict(sorted(flat.items()))))


def parameters_message(node_name: str, flat: Mapping[str, Any]) -> bytes:
    """The serialized std_msgs/String of parameters_yaml: what the node publishes and its bag records."""
    return serialize_message(String(data=parameters_yaml(node_name, flat)))


class ControllerLog:
    """Serialize-and-enqueue logging of one controller run into a bag directory."""

    def __init__(self, path: str | Path, *, node_name: str, fully_qualified_name: str, state_topic: str,
                 command_topic: str, qos: Mapping[str, QoSProfile], clock_ns: Callable[[], int],
                 arm_prefix: str = '', queue_capacity: int = 50_000, sim_time: bool = False):
        base = fully_qualified_name.rstrip('/')
        self.topics = {'state': state_topic, 'command': command_topic,
                       'telemetry': f'{base}/telemetry', 'parameters': f'{base}/parameters'}
        types = {'state': 'sensor_msgs/msg/JointState', 'command': 'std_msgs/msg/Float64MultiArray',
                 'telemetry': 'std_msgs/msg/Float64MultiArray', 'parameters': 'std_msgs/msg/String'}
        specs = [TopicSpec(self.topics[role], types[role], (qos_to_dict(qos.get(role, RECORDED_DEFAULT_QOS)),))
                 for role in types]
        custom = {ROLE_KEYS[role]: topic for role, topic in self.topics.items()}
        custom['sit_controller.node'] = fully_qualified_name
        custom['sit_controller.arm_prefix'] = arm_prefix
        self.log_time_offset_ns = time.time_ns() - clock_ns() if sim_time else 0
        custom[LOG_TIME_OFFSET_KEY] = str(self.log_time_offset_ns)
        self.node_name = node_name
        self.writer = BagWriter(path, specs, queue_capacity=queue_capacity, custom_data=custom)
        offset_ns = self.log_time_offset_ns
        self._clock_ns = (lambda: clock_ns() + offset_ns) if offset_ns else clock_ns
        self._state_topic, self._command_topic = self.topics['state'], self.topics['command']
        self._telemetry_topic = self.topics['telemetry']
        self._command_cdr: cdr.Float64ArrayEncoder | None = None      # made at the first array command
        self._telemetry_cdr = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())

    def state(self, msg, log_time_ns: int | None = None) -> bool:
        """A JointState as received (message or its serialized bytes); log_time_ns on the node clock."""
        data = msg if isinstance(msg, bytes) else serialize_message(msg)
        return self.writer.write(self._state_topic, data, self._clock_ns() if log_time_ns is None
                                 else log_time_ns + self.log_time_offset_ns)

    def command(self, msg) -> bool:
        """The command as sent: its serialized bytes, the (n,) array of efforts, or the message."""
        if isinstance(msg, np.ndarray):
            if self._command_cdr is None or self._command_cdr.size != msg.size:
                self._command_cdr = cdr.Float64ArrayEncoder(msg.size)
            np.copyto(self._command_cdr.data, msg)
            data = self._command_cdr.to_bytes()
        else:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
        return self.writer.write(self._command_topic, data, self._clock_ns())

    def telemetry(self, msg) -> bool:
        """The tick's telemetry: serialized bytes, the (telemetry.SIZE,) vector, or the message."""
        if isinstance(msg, np.ndarray):
            np.copyto(self._telemetry_cdr.data, msg)
            data = self._telemetry_cdr.to_bytes()
        else:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
        return self.writer.write(self._telemetry_topic, data, self._clock_ns())

    def parameters(self, msg: bytes | Mapping[str, Any]) -> bool:
        """All core parameters now in force (at start and after each accepted change): the published
        message's serialized bytes, or the flat parameters (parameters_message)."""
        data = msg if isinstance(msg, bytes) else parameters_message(self.node_name, msg)
        return self.writer.write(self.topics['parameters'], data, self._clock_ns())

    @property
    def dropped(self) -> int:
        """Messages lost because the writer fell behind (also in metadata.yaml custom_data)."""
        return self.writer.dropped

    def progress(self) -> tuple[int, int, int]:
        """(queued, written, on disk) messages: BagWriter.progress."""
        return self.writer.progress()

    def close(self) -> dict:
        """Finalize the bag (idempotent); returns its rosbag2 metadata."""
        return self.writer.close()
