"""The forwarder model (sim_bridge.forwarder) without ROS: the robot-side rules for commands."""
import math

import numpy as np
import pytest

from sim_bridge.forwarder import (
    COUNTERS,
    CommandVerdict,
    ControllerState,
    Forwarder,
    RobotError,
    RobotMode,
    TickVerdict,
)
from sit_controller.contract.health import Level
from sit_controller.models import HOME_Q, JOINT_NAMES

N = len(JOINT_NAMES)
LOSS_TICKS = 5
Q0 = np.asarray(HOME_Q, dtype=float)


def effort(first: float) -> np.ndarray:
    return np.array([first] + [0.0] * (N - 1))


def commanded(value: float = 2.0, **kwargs) -> Forwarder:
    forwarder = Forwarder(Q0, **kwargs)
    assert forwarder.command(effort(value)) is CommandVerdict.ACCEPTED
    return forwarder


def miss(forwarder: Forwarder, ticks: int):
    """`ticks` ticks with no command taken in between (the first one answers a pending command); the last one."""
    return [forwarder.tick(Q0) for _ in range(ticks)][-1]


def test_torque_is_zero_before_the_first_command():
    tick = Forwarder(Q0).tick(Q0)
    assert np.array_equal(tick.torque_nm, np.zeros(N))


def test_ticks_before_the_first_command_are_idle_not_missed():
    forwarder = Forwarder(Q0, comms_loss_ticks=LOSS_TICKS)
    ticks = [forwarder.tick(Q0) for _ in range(3 * LOSS_TICKS)]
    assert {tick.verdict for tick in ticks} == {TickVerdict.IDLE}
    assert forwarder.robot_mode is RobotMode.MOVE and forwarder.consecutive_missed == 0


def test_accepted_command_is_the_torque_of_the_next_tick():
    tick = commanded(2.0).tick(Q0)
    assert tick.verdict is TickVerdict.ANSWERED
    assert np.array_equal(tick.torque_nm, effort(2.0))


def test_last_command_is_held_on_ticks_without_a_new_one():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)                                   # the answer
    tick = miss(forwarder, 1000)
    assert tick.verdict is TickVerdict.MISSED and tick.missed_ticks == 1000
    assert np.array_equal(tick.torque_nm, effort(2.0))


def test_a_non_finite_command_is_dropped_leaving_the_last_one_held():
    forwarder = commanded(2.0)
    for bad in (math.nan, math.inf, -math.inf):
        assert forwarder.command(effort(bad)) is CommandVerdict.DROPPED_NON_FINITE
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(2.0))
    assert forwarder.counts[CommandVerdict.DROPPED_NON_FINITE.value] == 3


def test_wrong_size_command_is_rejected_holding_the_last_one_active():
    forwarder = commanded(2.0, wrong_size_deactivates=False)
    assert forwarder.command(np.ones(N - 4)) is CommandVerdict.REJECTED_WRONG_SIZE
    assert forwarder.command(np.ones(N + 1)) is CommandVerdict.REJECTED_WRONG_SIZE
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(2.0))
    assert forwarder.state is ControllerState.ACTIVE


def test_unreadable_command_is_judged_as_the_wrong_size():
    assert Forwarder(Q0).command(None) is CommandVerdict.REJECTED_WRONG_SIZE


def test_wrong_size_deactivates_the_controller_by_default_as_on_jazzy():
    forwarder = commanded(2.0)
    assert forwarder.command(np.ones(3)) is CommandVerdict.REJECTED_WRONG_SIZE
    assert forwarder.state is ControllerState.INACTIVE
    assert np.array_equal(forwarder.tick(Q0).torque_nm, np.zeros(N))
    assert forwarder.counts['deactivations'] == 1


def test_deactivate_writes_zero():
    forwarder = commanded(2.0)
    forwarder.deactivate()
    tick = forwarder.tick(Q0)
    assert forwarder.state is ControllerState.INACTIVE and tick.verdict is TickVerdict.IDLE
    assert np.array_equal(tick.torque_nm, np.zeros(N))


def test_commands_are_discarded_while_inactive():
    forwarder = commanded(2.0)
    forwarder.deactivate()
    assert forwarder.command(effort(4.0)) is CommandVerdict.REJECTED_INACTIVE
    assert np.array_equal(forwarder.tick(Q0).torque_nm, np.zeros(N))


def test_activate_starts_from_zero_until_a_new_command():
    forwarder = commanded(2.0)
    forwarder.deactivate()
    forwarder.activate()
    tick = forwarder.tick(Q0)
    assert forwarder.state is ControllerState.ACTIVE and tick.verdict is TickVerdict.IDLE
    assert np.array_equal(tick.torque_nm, np.zeros(N))
    assert forwarder.command(effort(3.0)) is CommandVerdict.ACCEPTED
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(3.0))


def test_spawned_inactive_discards_commands_until_its_first_activation():
    forwarder = Forwarder(Q0, active=False)
    assert forwarder.state is ControllerState.INACTIVE and forwarder.counts['deactivations'] == 0
    assert forwarder.command(effort(4.0)) is CommandVerdict.REJECTED_INACTIVE
    assert not forwarder.commanded and np.array_equal(forwarder.tick(Q0).torque_nm, np.zeros(N))
    forwarder.activate()
    assert forwarder.command(effort(3.0)) is CommandVerdict.ACCEPTED
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(3.0))


def test_without_comms_loss_ticks_misses_never_stop_the_robot():
    forwarder = commanded(2.0)
    miss(forwarder, 100 * LOSS_TICKS)
    assert forwarder.robot_mode is RobotMode.MOVE


def test_reflex_stops_the_robot_on_the_comms_loss_ticks_th_miss():
    forwarder = commanded(2.0, comms_loss_ticks=LOSS_TICKS)
    forwarder.tick(Q0)                                   # the answer
    before = miss(forwarder, LOSS_TICKS - 1)
    assert before.verdict is TickVerdict.MISSED and np.array_equal(before.torque_nm, effort(2.0))
    stop = forwarder.tick(Q0)
    assert stop.verdict is TickVerdict.REFLEX and stop.missed_ticks == LOSS_TICKS
    assert np.array_equal(stop.torque_nm, np.zeros(N))
    assert forwarder.robot_mode is RobotMode.REFLEX and forwarder.counts['comms_violations'] == 1


def test_ticks_in_a_reflex_are_idle():
    forwarder = commanded(2.0, comms_loss_ticks=LOSS_TICKS)
    miss(forwarder, LOSS_TICKS + 1)
    assert forwarder.tick(Q0).verdict is TickVerdict.IDLE
    assert forwarder.counts['comms_violations'] == 1


def test_commands_are_refused_in_a_reflex():
    forwarder = commanded(2.0, comms_loss_ticks=LOSS_TICKS)
    miss(forwarder, LOSS_TICKS + 1)
    assert forwarder.command(effort(4.0)) is CommandVerdict.REJECTED_WHILE_STOPPED
    assert np.array_equal(forwarder.tick(Q0).torque_nm, np.zeros(N))


def test_recover_leaves_the_reflex_at_zero_torque_expecting_no_command():
    forwarder = commanded(2.0, comms_loss_ticks=LOSS_TICKS)
    miss(forwarder, LOSS_TICKS + 1)
    assert forwarder.recover()
    ticks = [forwarder.tick(Q0) for _ in range(2 * LOSS_TICKS)]
    assert forwarder.robot_mode is RobotMode.MOVE
    assert {tick.verdict for tick in ticks} == {TickVerdict.IDLE}
    assert forwarder.command(effort(5.0)) is CommandVerdict.ACCEPTED
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(5.0))


def test_velocity_reflex_stops_the_robot_with_its_own_error_until_recovery():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    assert forwarder.reflex(RobotError.JOINT_VELOCITY_VIOLATION)
    assert not forwarder.reflex(RobotError.JOINT_VELOCITY_VIOLATION)        # already stopped: counted once
    assert forwarder.current_error is RobotError.JOINT_VELOCITY_VIOLATION
    assert np.array_equal(forwarder.tick(Q0).torque_nm, np.zeros(N))
    assert forwarder.command(effort(4.0)) is CommandVerdict.REJECTED_WHILE_STOPPED
    assert forwarder.health(None) == (Level.ERROR, 'joint_velocity_violation')
    status = forwarder.status()
    assert status['current_error'] == 'joint_velocity_violation' and not status['comms_violation']
    assert (forwarder.counts['velocity_violations'], forwarder.counts['comms_violations']) == (1, 0)
    assert forwarder.recover() and forwarder.current_error is None
    assert forwarder.command(effort(5.0)) is CommandVerdict.ACCEPTED


def test_recover_without_a_reflex_changes_nothing():
    forwarder = commanded(2.0)
    assert not forwarder.recover()
    assert np.array_equal(forwarder.tick(Q0).torque_nm, effort(2.0))


def test_an_answer_reports_the_run_of_misses_it_ended():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    miss(forwarder, 7)
    forwarder.command(effort(2.0))
    tick = forwarder.tick(Q0)
    assert tick.verdict is TickVerdict.ANSWERED and tick.missed_ticks == 7
    assert forwarder.consecutive_missed == 0


def test_held_nonzero_ticks_count_the_ticks_without_a_new_command():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    miss(forwarder, 30)
    assert forwarder.held_nonzero_ticks == 30 and forwarder.held_nonzero_ticks_max == 30


def test_a_new_command_ends_the_held_run_recording_its_length():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    miss(forwarder, 30)
    forwarder.command(effort(1.0))
    forwarder.tick(Q0)
    miss(forwarder, 10)
    assert forwarder.held_nonzero_ticks == 10
    assert forwarder.held_nonzero_ticks_last == 30 and forwarder.held_nonzero_ticks_max == 30


def test_a_held_zero_command_is_not_counted_as_held():
    forwarder = commanded(0.0)
    miss(forwarder, 30)
    assert forwarder.held_nonzero_ticks == 0 and forwarder.held_nonzero_ticks_max == 0


def test_drift_is_the_largest_joint_excursion_since_the_last_nonzero_command():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)                                   # k0: the command is applied at Q0
    excursions = [0.01, -0.03, 0.02]
    for joint, offset in enumerate(excursions):
        q = Q0.copy()
        q[joint] += offset
        forwarder.tick(q)
    assert forwarder.ticks_since_nonzero_command == len(excursions)
    assert forwarder.drift_since_nonzero_command_rad == pytest.approx(max(abs(e) for e in excursions))


def test_drift_restarts_at_a_new_nonzero_command():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    moved = Q0 + 0.05
    forwarder.tick(moved)
    forwarder.command(effort(1.0))
    forwarder.tick(moved)                                # the new k0
    forwarder.tick(moved + 0.001)
    assert forwarder.ticks_since_nonzero_command == 1
    assert forwarder.drift_since_nonzero_command_rad == pytest.approx(0.001)


def test_drift_keeps_its_reference_across_zero_commands():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    forwarder.command(np.zeros(N))                       # the guard's zero: the arm may still move
    forwarder.tick(Q0 + 0.004)
    assert forwarder.ticks_since_nonzero_command == 1
    assert forwarder.drift_since_nonzero_command_rad == pytest.approx(0.004)


def test_health_is_error_in_a_reflex():
    forwarder = commanded(2.0, comms_loss_ticks=LOSS_TICKS)
    miss(forwarder, LOSS_TICKS + 1)
    assert forwarder.health(None) == (Level.ERROR, 'communication_constraints_violation')


def test_health_warns_from_one_judged_miss():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    miss(forwarder, 1)
    assert forwarder.health(3)[0] is Level.WARN


def test_health_errors_once_the_judged_misses_reach_the_threshold():
    forwarder = commanded(2.0)
    forwarder.tick(Q0)
    miss(forwarder, 3)
    level, message = forwarder.health(3)
    assert level is Level.ERROR and 'no command for the last 3' in message


def test_health_ignores_misses_when_they_are_not_judged():
    forwarder = commanded(2.0)
    miss(forwarder, 100)
    assert forwarder.health(None) == (Level.OK, 'running')


def test_health_warns_once_a_command_was_rejected():
    forwarder = commanded(2.0)
    forwarder.command(np.ones(2))
    assert forwarder.health(None)[0] is Level.WARN


def test_status_reports_every_counter_under_its_key():
    forwarder = commanded(2.0)
    forwarder.command(effort(math.nan))
    status = forwarder.status()
    assert set(COUNTERS) <= set(status)
    assert status['commands_accepted'] == 1 and status['dropped_non_finite'] == 1
    assert status['held_command_nm'] == effort(2.0).tolist() and status['controller_state'] == 'active'


def test_arm_envelope_since_the_last_nonzero_command():
    """Per joint: the range of q and the largest |dq| over the ticks since the last new non-zero
    command, restarted by the next one."""
    forwarder = commanded(2.0)
    forwarder.tick(Q0, np.zeros(N))
    path = [(Q0 + 0.01, np.full(N, 0.5)), (Q0 - 0.03, np.full(N, -0.8)), (Q0, np.full(N, 0.1))]
    for q, dq in path:
        forwarder.tick(q, dq)
    np.testing.assert_allclose(forwarder.q_min_since_nonzero_command_rad, Q0 - 0.03)
    np.testing.assert_allclose(forwarder.q_max_since_nonzero_command_rad, Q0 + 0.01)
    np.testing.assert_allclose(forwarder.speed_max_since_nonzero_command_rad_s, np.full(N, 0.8))
    assert forwarder.drift_since_nonzero_command_rad == pytest.approx(0.03)
    status = forwarder.status()
    assert status['speed_max_since_nonzero_command_rad_s'] == [0.8] * N
    forwarder.command(effort(1.0))
    forwarder.tick(Q0 + 0.5, np.full(N, 2.0))            # the new command's tick: the envelope restarts there
    np.testing.assert_allclose(forwarder.q_min_since_nonzero_command_rad, Q0 + 0.5)
    assert not forwarder.speed_max_since_nonzero_command_rad_s.any()
