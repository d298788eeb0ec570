"""sim_bridge.robot_state writes q, dq, tau_J, stamps, robot mode and error flags into rclpy's own
serialization of franka_msgs/FrankaRobotState: what rclpy deserializes is what was written."""
import numpy as np
import pytest
from franka_msgs.msg import FrankaRobotState
from rclpy.serialization import deserialize_message

from sim_bridge.forwarder import Forwarder, RobotError
from sim_bridge.robot_state import RobotStateEncoder, robot_mode
from sit_controller.models import HOME_Q, JOINT_NAMES

NAMES = ['left_' + name for name in JOINT_NAMES]


def decoded(encoder: RobotStateEncoder) -> FrankaRobotState:
    return deserialize_message(encoder.to_bytes(), FrankaRobotState)


def test_fields_written_in_place_decode_as_written():
    encoder = RobotStateEncoder(NAMES, 'left_fr3_link0')
    rng = np.random.default_rng(3)
    q, dq, tau = rng.normal(size=(3, len(NAMES)))
    np.copyto(encoder.position, q)
    np.copyto(encoder.velocity, dq)
    np.copyto(encoder.effort, tau)
    encoder.set_stamp(12, 345_000_000, 12.345)
    msg = decoded(encoder)
    joints = msg.measured_joint_state
    assert list(joints.name) == NAMES and joints.header.frame_id == 'left_fr3_link0'
    np.testing.assert_array_equal(joints.position, q)
    np.testing.assert_array_equal(joints.velocity, dq)
    np.testing.assert_array_equal(joints.effort, tau)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_000_000)
    assert (joints.header.stamp.sec, joints.header.stamp.nanosec) == (12, 345_000_000)
    assert msg.time == 12.345


@pytest.mark.parametrize('error', list(RobotError))
def test_a_reflex_sets_its_mode_with_its_error_flag(error):
    encoder = RobotStateEncoder(NAMES)
    encoder.set_mode(FrankaRobotState.ROBOT_MODE_REFLEX, error)
    msg = decoded(encoder)
    assert msg.robot_mode == FrankaRobotState.ROBOT_MODE_REFLEX
    assert {e for e in RobotError if getattr(msg.current_errors, e.value)} == {error}
    assert {e for e in RobotError if getattr(msg.last_motion_errors, e.value)} == {error}


@pytest.mark.parametrize('error', list(RobotError))
def test_last_motion_errors_keep_a_reflex_after_recovery(error):
    encoder = RobotStateEncoder(NAMES)
    encoder.set_mode(FrankaRobotState.ROBOT_MODE_REFLEX, error)
    encoder.set_mode(FrankaRobotState.ROBOT_MODE_MOVE, None)
    msg = decoded(encoder)
    assert msg.robot_mode == FrankaRobotState.ROBOT_MODE_MOVE
    assert not any(getattr(msg.current_errors, e.value) for e in RobotError)
    assert getattr(msg.last_motion_errors, error.value)


def test_robot_mode_follows_the_forwarder():
    forwarder = Forwarder(HOME_Q)
    assert robot_mode(forwarder) == FrankaRobotState.ROBOT_MODE_MOVE
    forwarder.reflex(RobotError.JOINT_VELOCITY_VIOLATION)
    assert robot_mode(forwarder) == FrankaRobotState.ROBOT_MODE_REFLEX
    forwarder.recover()
    forwarder.deactivate()
    assert robot_mode(forwarder) == FrankaRobotState.ROBOT_MODE_IDLE
