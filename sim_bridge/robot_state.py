"""The bridge's `franka_msgs/msg/FrankaRobotState`, as franka_robot_state_broadcaster publishes it on
`~/robot_state` (default /franka_robot_state_broadcaster/robot_state, QoS SystemDefaultsQoS).

Filled: header.stamp and measured_joint_state (names, base frame, position q, velocity dq, effort
tau_J), robot_mode (ROBOT_MODE_REFLEX in a reflex, ROBOT_MODE_IDLE while the forwarder is inactive,
else ROBOT_MODE_MOVE), current_errors (the reflex's flag while in it), last_motion_errors (the flag of
the last reflex, kept after recovery, as libfranka's last_motion_errors), time (sim time, s). Every
other field keeps its zero.

The message is large (nested headers, four JointStates, poses): serializing it through rclpy costs
far more than the 1 kHz loop can spare, so `RobotStateEncoder` serializes one template with rclpy and
then writes only the filled fields into those bytes. Their offsets are found in rclpy's own output
(a sentinel written into the field, then located; padding bytes may differ between two
serializations, so nothing relies on them), so the layout is the middleware's, not a guess.
"""
from __future__ import annotations

import struct

import numpy as np
from franka_msgs.msg import Errors, FrankaRobotState
from rclpy.serialization import serialize_message

from sim_bridge.forwarder import ControllerState, Forwarder, RobotError
from sit_controller.models import JOINT_NAMES
from sit_controller.ros.qos import ROBOT_STATE_QOS

BASE_FRAME = 'fr3_link0'
_STAMP = struct.Struct('<iI')
_SENTINEL_STAMP = (0x1234_5678, 0x1ABC_DEF0)
_SENTINEL_MODE = 0xA5
ERROR_FLAGS = tuple(Errors.get_fields_and_field_types())   # the flags of franka_msgs/Errors, in wire order


def _locate(template: bytes, marked: bytes, sentinel: bytes) -> int:
    """Offset of the one occurrence of sentinel in marked (template with one field set to it)."""
    offset = marked.find(sentinel)
    if len(marked) != len(template) or offset < 0 or marked.find(sentinel, offset + 1) >= 0:
        raise RuntimeError('FrankaRobotState layout: a patched field has no unique, fixed-size place')
    return offset


def _errors_offset(template: bytes, msg: FrankaRobotState, field: str, prefix: bytes = b'') -> int:
    """Offset of msg.<field> (franka_msgs/Errors: bools, one byte each, no padding between them),
    found with all its flags set, after `prefix` (bytes that precede it in the message)."""
    errors = getattr(msg, field)
    for flag in ERROR_FLAGS:
        setattr(errors, flag, True)
    offset = _locate(template, serialize_message(msg), prefix + b'\x01' * len(ERROR_FLAGS)) + len(prefix)
    for flag in ERROR_FLAGS:
        setattr(errors, flag, False)
    return offset


class RobotStateEncoder:
    """FrankaRobotState bytes with q, dq, tau_J, stamp, robot mode and error flags written in place.

    `position`, `velocity`, `effort` are float64 views into the message: copy into them, then
    `to_bytes()`."""

    def __init__(self, joint_names: list[str], base_frame: str = BASE_FRAME):
        msg = FrankaRobotState()
        for joint_state in (msg.measured_joint_state, msg.desired_joint_state, msg.measured_joint_motor_state,
                            msg.tau_ext_hat_filtered):
            joint_state.name = list(joint_names)
            joint_state.header.frame_id = base_frame
            joint_state.position = joint_state.velocity = joint_state.effort = [0.0] * len(joint_names)
        template = serialize_message(msg)
        self._buffer = bytearray(template)
        n = len(joint_names)
        sentinels = {field: np.arange(1, n + 1) * (1.0 + 1e-9 * k) + 1e6 * k
                     for k, field in enumerate(('position', 'velocity', 'effort'), start=1)}
        arrays = {}
        for field, sentinel in sentinels.items():
            setattr(msg.measured_joint_state, field, sentinel.tolist())
            offset = _locate(template, serialize_message(msg), sentinel.tobytes())
            setattr(msg.measured_joint_state, field, [0.0] * n)
            arrays[field] = np.frombuffer(self._buffer, np.float64, n, offset)
        self.position, self.velocity, self.effort = arrays['position'], arrays['velocity'], arrays['effort']
        self._stamp_offsets = []
        for header in (msg.header, msg.measured_joint_state.header):
            header.stamp.sec, header.stamp.nanosec = _SENTINEL_STAMP
            self._stamp_offsets.append(_locate(template, serialize_message(msg), _STAMP.pack(*_SENTINEL_STAMP)))
            header.stamp.sec = header.stamp.nanosec = 0
        msg.time = 12345.678901
        self._time = np.frombuffer(self._buffer, np.float64, 1,
                                   _locate(template, serialize_message(msg), struct.pack('<d', msg.time)))
        msg.time = 0.0
        msg.robot_mode = _SENTINEL_MODE     # robot_mode (uint8) comes right before current_errors
        self._mode_offset = _errors_offset(template, msg, 'current_errors', bytes([_SENTINEL_MODE])) - 1
        msg.robot_mode = 0
        errors_offsets = {field: _errors_offset(template, msg, field) for field in ('current_errors',
                                                                                 'last_motion_errors')}
        self._flags = {(field, error): offset + ERROR_FLAGS.index(error.value)
                       for field, offset in errors_offsets.items() for error in RobotError}

    def set_stamp(self, sec: int, nanosec: int, time_s: float) -> None:
        """header.stamp and measured_joint_state.header.stamp = (sec, nanosec); time = time_s."""
        for offset in self._stamp_offsets:
            _STAMP.pack_into(self._buffer, offset, sec, nanosec)
        self._time[0] = time_s

    def set_mode(self, robot_mode: int, current_error: RobotError | None) -> None:
        """robot_mode (a FrankaRobotState.ROBOT_MODE_* value) and current_errors: only current_error's
        flag set; that flag also goes into last_motion_errors (the others cleared there) and stays."""
        self._buffer[self._mode_offset] = robot_mode
        for (field, error), offset in self._flags.items():
            if field == 'current_errors' or current_error is not None:
                self._buffer[offset] = error is current_error

    def to_bytes(self) -> bytes:
        """The serialized message."""
        return bytes(self._buffer)


def robot_mode(forwarder: Forwarder) -> int:
    """FrankaRobotState.robot_mode of the simulated robot: REFLEX in a reflex, IDLE with the forwarder
    inactive (franka_hardware stopped the control loop), else MOVE (torque control running)."""
    if forwarder.stopped:
        return FrankaRobotState.ROBOT_MODE_REFLEX
    if forwarder.state is ControllerState.INACTIVE:
        return FrankaRobotState.ROBOT_MODE_IDLE
    return FrankaRobotState.ROBOT_MODE_MOVE


class RobotStatePublisher:
    """The bridge's robot_state publisher: every `every_ticks` ticks, the plant's true q, dq and the
    measured tau_J with the forwarder's mode and error (module docstring)."""

    def __init__(self, node, parameters: dict):
        """Names and base frame with parameters['arm_prefix']; robot_state_topic, robot_state_every_ticks."""
        prefix = parameters['arm_prefix']
        self.encoder = RobotStateEncoder([prefix + name for name in JOINT_NAMES], prefix + BASE_FRAME)
        self.every_ticks = parameters['robot_state_every_ticks']
        self.publisher = node.create_publisher(FrankaRobotState, parameters['robot_state_topic'], ROBOT_STATE_QOS)
        self._mode = (None, None)

    def publish(self, tick: int, stamp: tuple[int, int], time_s: float, q, dq, tau_j,
                forwarder: Forwarder) -> None:
        """Publish on every every_ticks-th tick (a no-op on the others)."""
        if tick % self.every_ticks:
            return
        encoder = self.encoder
        encoder.set_stamp(*stamp, time_s)
        np.copyto(encoder.position, q)
        np.copyto(encoder.velocity, dq)
        np.copyto(encoder.effort, tau_j)
        mode = (robot_mode(forwarder), forwarder.current_error)
        if mode != self._mode:
            encoder.set_mode(*mode)
            self._mode = mode
        self.publisher.publish(encoder.to_bytes())

