"""The plant-side joint_velocity_violation reflex: which joint broke the position-dependent speed limit;
a raw command that drives a joint fast into its end fires it, the controller's fastest accepted
approach toward every joint end never does."""
import tracemalloc

import numpy as np
import pytest

from sim_bridge.plant import Fr3Plant
from sim_bridge.velocity_reflex import NO_VIOLATION, joint_velocity_violation, violation_message
from sit_controller.core.config import ControllerConfig
from sit_controller.core.controller import check_joint_reference
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.references import QuinticJointReference
from sit_controller.models import HOME_Q, Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD, TAU_MAX_NM
from sit_controller.models.velocity_limits import lower_joint_velocity_limits_rad_s, upper_joint_velocity_limits_rad_s
from sit_controller.paths import config_dir

JOINTS = range(7)


@pytest.mark.parametrize('joint', JOINTS)
def test_reflex_fires_exactly_beyond_the_robot_limit_naming_the_joint(joint):
    q = HOME_Q.copy()
    q[joint] = Q_MAX_TIGHT_RAD[joint] - 0.05
    upper = upper_joint_velocity_limits_rad_s(q, 0.0)[joint]
    lower = lower_joint_velocity_limits_rad_s(q, 0.0)[joint]
    for speed, fired in ((upper, False), (upper + 1e-4, True), (lower, False), (lower - 1e-4, True), (0.0, False)):
        dq = np.zeros(7)
        dq[joint] = speed
        assert joint_velocity_violation(q, dq) == (joint if fired else NO_VIOLATION)


def test_reflex_check_allocates_nothing():
    q, dq = HOME_Q.copy(), np.zeros(7)
    joint_velocity_violation(q, dq)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(1000):
        joint_velocity_violation(q, dq)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    assert sum(stat.size_diff for stat in after.compare_to(before, 'filename')) < 2048


@pytest.mark.parametrize('joint, end', [(0, 1), (3, -1), (5, -1), (6, 1)])
def test_raw_command_driving_a_joint_fast_into_its_end_fires_the_reflex(joint, end):
    """No controller: a constant torque toward the end accelerates the joint until, near the end, its
    speed is above what the robot allows there."""
    plant = Fr3Plant()
    start = HOME_Q.copy()
    start[joint] = Q_MAX_TIGHT_RAD[joint] - 0.6 if end > 0 else Q_MIN_TIGHT_RAD[joint] + 0.6
    plant.reset(start)
    command = np.zeros(7)
    command[joint] = end * 0.5 * TAU_MAX_NM[joint]
    fired = NO_VIOLATION
    for _ in range(2000):
        _, q, dq, _ = plant.observe()
        fired = joint_velocity_violation(q, dq)
        if fired != NO_VIOLATION:
            break
        plant.step(command)
    assert fired == joint
    assert end * dq[joint] > 0.0 and Q_MIN_TIGHT_RAD[joint] < q[joint] < Q_MAX_TIGHT_RAD[joint]  # caught on the way
    assert f'fr3_joint{joint + 1} dq = {dq[joint]:.4f} rad/s outside' in violation_message(fired, q, dq)


def joint_space_parameters():
    return read_node_parameters(config_dir() / 'controller_joint_space.yaml')


def fastest_accepted_duration_s(config: ControllerConfig, goal: np.ndarray) -> float:
    """The shortest quintic duration from HOME_Q to goal the reference check accepts (bisection, 0.1 %)."""
    accepted_s, refused_s = 10.0, 0.05
    while accepted_s / refused_s > 1.001:
        duration_s = (accepted_s * refused_s) ** 0.5
        reference = QuinticJointReference(HOME_Q, goal, duration_s, 7)
        reference.arm(HOME_Q)
        try:
            check_joint_reference(reference, config.reference_limits(),
                                  config.parameters['constraints.reference_speed_margin_rad_s'])
            accepted_s = duration_s
        except ConfigError:
            refused_s = duration_s
    return accepted_s


@pytest.mark.parametrize('end', [1, -1])
@pytest.mark.parametrize('joint', JOINTS)
def test_fastest_accepted_approach_to_each_joint_end_never_fires_the_reflex(joint, end):
    """Case a's gains, a quintic from home to 31 mrad inside one joint end in the shortest duration the
    reference check accepts (the reference rides m_v below the robot's limit somewhere on the way): the
    closed loop (SIT law + plant) stays inside the position-dependent limit on every tick."""
    base = ControllerConfig.from_parameters(joint_space_parameters())
    margin_rad = base.parameters['constraints.reference_margin_rad'] + 1e-3
    goal = HOME_Q.copy()
    goal[joint] = Q_MAX_TIGHT_RAD[joint] - margin_rad if end > 0 else Q_MIN_TIGHT_RAD[joint] + margin_rad
    duration_s = fastest_accepted_duration_s(base, goal)
    controller = SitController(base.with_changes({'reference.start_rad': list(HOME_Q), 'reference.goal_rad': list(goal),
                                                  'reference.duration_s': duration_s}))
    plant = Fr3Plant()
    plant.reset(HOME_Q)
    peak_speed = 0.0
    for k in range(round((duration_s + 0.5) / plant.dt_s)):
        t_s, q, dq, _ = plant.observe()
        if k == 0:
            controller.arm(t_s, q, dq)
        violation = joint_velocity_violation(q, dq)
        assert violation == NO_VIOLATION, violation_message(violation, q, dq)
        peak_speed = max(peak_speed, abs(dq[joint]))
        plant.step(controller.step(t_s, q, dq))
    assert peak_speed > 0.5                                  # a real approach, not a crawl
    assert abs(plant.observe()[1][joint] - goal[joint]) < 0.01
