"""The FR3's position-dependent joint speed limits: the formula, the constraint set that keeps c inside
them near each joint end, and the reference checks that refuse a path needing more speed there."""
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.constraints import ConstraintLaw
from sit_controller.core.controller import check_joint_reference
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.references import QuinticJointReference
from sit_controller.core.task_space import build_task_and_reference, check_task_reference
from sit_controller.models import DQ_MAX_RAD_S, HOME_Q, Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD
from sit_controller.models.velocity_limits import (
    BRAKING_GAIN_RAD_S2,
    VELOCITY_OFFSET_RAD_S,
    VELOCITY_Q_LOWER_RAD,
    VELOCITY_Q_UPPER_RAD,
    lower_joint_velocity_limits_rad_s,
    upper_joint_velocity_limits_rad_s,
)

TOL = 1e-3
JOINTS = range(7)


@pytest.mark.parametrize('joint', JOINTS)
def test_upper_limit_at_hand_computed_points(joint):
    """q = q_up - (v + x)^2 / a gives sqrt(a (q_up - q)) = v + x, so dq_upper = x - tol; within v^2 / a
    of q_up and beyond it the limit is -tol; far away it is dq_max - tol."""
    v, a, q_up = VELOCITY_OFFSET_RAD_S[joint], BRAKING_GAIN_RAD_S2[joint], VELOCITY_Q_UPPER_RAD[joint]
    for speed in (0.1, 0.5, 1.0, 2.0):
        q = HOME_Q.copy()
        q[joint] = q_up - (v + speed) ** 2 / a
        assert upper_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(speed - TOL, abs=1e-12)
    for q_joint in (q_up - 0.5 * v**2 / a, q_up, q_up + 0.1):
        q = HOME_Q.copy()
        q[joint] = q_joint
        assert upper_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(-TOL, abs=1e-12)
    q = HOME_Q.copy()
    q[joint] = q_up - (v + DQ_MAX_RAD_S[joint] + 1.0) ** 2 / a
    assert upper_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(DQ_MAX_RAD_S[joint] - TOL, abs=1e-12)


@pytest.mark.parametrize('joint', JOINTS)
def test_lower_limit_at_hand_computed_points(joint):
    """The mirror image at q_lo: q = q_lo + (v + x)^2 / a gives dq_lower = -x + tol."""
    v, a, q_lo = VELOCITY_OFFSET_RAD_S[joint], BRAKING_GAIN_RAD_S2[joint], VELOCITY_Q_LOWER_RAD[joint]
    for speed in (0.1, 0.5, 1.0, 2.0):
        q = HOME_Q.copy()
        q[joint] = q_lo + (v + speed) ** 2 / a
        assert lower_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(-speed + TOL, abs=1e-12)
    for q_joint in (q_lo + 0.5 * v**2 / a, q_lo, q_lo - 0.1):
        q = HOME_Q.copy()
        q[joint] = q_joint
        assert lower_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(TOL, abs=1e-12)
    q = HOME_Q.copy()
    q[joint] = q_lo + (v + DQ_MAX_RAD_S[joint] + 1.0) ** 2 / a
    assert lower_joint_velocity_limits_rad_s(q)[joint] == pytest.approx(-DQ_MAX_RAD_S[joint] + TOL, abs=1e-12)


def test_limits_at_worked_examples():
    """Values worked by hand: joint 4 at q = -1: -0.3 + sqrt(8 (-0.1458 + 1)) - 0.001 = 2.313116; joint 2
    at q = 1.5: -0.2 + sqrt(5.17 (1.7918 - 1.5)) - 0.001 = 1.027253 up, 0.2 - sqrt(5.17 (1.5 + 1.7918))
    = -3.925 clipped at -2.62, + 0.001 down."""
    q = HOME_Q.copy()
    q[3], q[1] = -1.0, 1.5
    assert upper_joint_velocity_limits_rad_s(q)[3] == pytest.approx(2.313116, abs=1e-6)
    assert upper_joint_velocity_limits_rad_s(q)[1] == pytest.approx(1.027253, abs=1e-6)
    assert lower_joint_velocity_limits_rad_s(q)[1] == pytest.approx(-2.619, abs=1e-12)


def near_end_positions(joint, end, distances_rad):
    """HOME_Q with `joint` at each distance inside its tight limit at `end` (+1 upper, -1 lower)."""
    for d in distances_rad:
        q = HOME_Q.copy()
        q[joint] = Q_MAX_TIGHT_RAD[joint] - d if end > 0 else Q_MIN_TIGHT_RAD[joint] + d
        yield q


def constraint_law(kappa=5.0, margin_c=0.05):
    return ConstraintLaw(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD, DQ_MAX_RAD_S, np.full(7, kappa), margin_c, 0.01, 50.0)


@pytest.mark.parametrize('end', [1, -1])
@pytest.mark.parametrize('joint', JOINTS)
def test_constraint_set_stays_inside_the_position_dependent_limits_near_each_end(joint, end):
    """The velocity the law keeps, [x_lo + c, x_hi - c], is c inside [dq_lower(q), dq_upper(q)]."""
    law = constraint_law()
    for q in near_end_positions(joint, end, (0.0, 0.002, 0.01, 0.03, 0.1, 0.3, 0.6, 1.0)):
        law.start(q, np.zeros(7), np.zeros(7))
        assert np.all(law.x_hi - law.margin_c <= upper_joint_velocity_limits_rad_s(q) - law.margin_c)
        assert np.all(law.x_lo + law.margin_c >= lower_joint_velocity_limits_rad_s(q) + law.margin_c)


@pytest.mark.parametrize('end', [1, -1])
@pytest.mark.parametrize('joint', JOINTS)
def test_constraint_bound_is_the_robot_limit_where_that_is_the_tightest(joint, end):
    """With a stiff position barrier (kappa = 500 1/s) the robot's limit is the binding one from a few mrad
    off the end up to where it reaches dq_max: the law's bound follows it there."""
    law = constraint_law(kappa=500.0)
    for q in near_end_positions(joint, end, (0.03, 0.1, 0.3)):
        law.start(q, np.zeros(7), np.zeros(7))
        if end > 0:
            assert law.x_hi[joint] == pytest.approx(upper_joint_velocity_limits_rad_s(q)[joint], abs=1e-12)
            assert law.x_hi[joint] < DQ_MAX_RAD_S[joint] - TOL
        else:
            assert law.x_lo[joint] == pytest.approx(lower_joint_velocity_limits_rad_s(q)[joint], abs=1e-12)
            assert law.x_lo[joint] > -DQ_MAX_RAD_S[joint] + TOL


@pytest.mark.parametrize('joint', JOINTS)
def test_a_speed_closer_than_c_to_the_robot_limit_is_outside_the_constraint_set(joint):
    law = constraint_law(kappa=500.0)
    q = next(near_end_positions(joint, 1, (0.1,)))
    allowed = upper_joint_velocity_limits_rad_s(q)[joint] - law.margin_c
    for speed, outside in ((allowed - 0.005, False), (allowed + 0.005, True)):
        dq = np.zeros(7)
        dq[joint] = speed
        law.start(q, dq, np.zeros(7))
        assert law.start_outside_margin == outside
        assert (law.xi[1, joint] > 0.0) == outside


def quintic_toward(joint, end, duration_s, start=HOME_Q):
    goal = next(near_end_positions(joint, end, (0.031,)))
    reference = QuinticJointReference(start, goal, duration_s, 7)
    reference.arm(start)
    return reference


def test_joint_quintic_too_fast_near_an_end_is_refused_with_the_shortest_duration():
    """Joint 4 from home to 31 mrad inside its lower limit in 1 s peaks at 1.875 |delta| / D = 1.23 rad/s,
    below dq_max, but near the end it moves faster than the robot allows there less m_v; the refusal
    names the shortest duration, which then passes."""
    limits = ControllerConfig.from_parameters({}).reference_limits()
    reference = quintic_toward(3, -1, 1.0)
    assert np.all(reference.peak_speed() < DQ_MAX_RAD_S)
    with pytest.raises(ConfigError, match=r"reference.duration_s.*at least ([0-9.]+) s: joint 4") as refused:
        check_joint_reference(reference, limits, 0.05)
    assert 'position-dependent' in str(refused.value)
    shortest_s = float(str(refused.value).split('at least ')[1].split(' s')[0])
    assert shortest_s > 1.0
    check_joint_reference(quintic_toward(3, -1, shortest_s * 1.001), limits, 0.05)
    with pytest.raises(ConfigError):
        check_joint_reference(quintic_toward(3, -1, shortest_s * 0.99), limits, 0.05)


def test_joint_path_into_the_band_where_rest_is_outside_the_limits_is_refused():
    """With no reference margin a goal on joint 1's tight limit sits where dq_upper - m_v < 0 (task space: joint
    space refuses a zero margin, which no error bound inside the barrier fits)."""
    limits = ControllerConfig.from_parameters({'task.space': 'task',
                                               'constraints.reference_margin_rad': 0.0}).reference_limits()
    goal = HOME_Q.copy()
    goal[0] = Q_MAX_TIGHT_RAD[0]
    reference = QuinticJointReference(HOME_Q, goal, 5.0, 7)
    reference.arm(HOME_Q)
    with pytest.raises(ConfigError, match=r"reference \(joint 1\).*farther from the joint end"):
        check_joint_reference(reference, limits, 0.05)


def test_task_reference_needing_more_speed_near_an_end_than_allowed_is_refused():
    """Case b's curve at a 0.7 s period: joint 4 swings toward its lower end at 1.56 rad/s, below dq_max
    but above what the robot allows at q = -2.6 less m_v."""
    config = ControllerConfig.from_parameters({
        'task.space': 'task', 'tbg.T_s': [1.5], 'reference.position.type': 'hypotrochoid',
        'reference.position.centre_m': [0.37, 0.0, 0.40], 'reference.position.period_s': 0.7,
        'reference.check_horizon_s': 4.0})
    task, reference = build_task_and_reference(config)
    task.evaluate(HOME_Q, np.zeros(7))
    reference.arm(task.x)
    with pytest.raises(ConfigError, match=r"reference \(joint 4\).*position-dependent") as refused:
        check_task_reference(task, reference, HOME_Q, config.reference_limits(), 4.0,
                             speed_margin_rad_s=config.parameters['constraints.reference_speed_margin_rad_s'])
    assert abs(refused.value.value) < DQ_MAX_RAD_S[3]
    with pytest.raises(ConfigError, match='position-dependent'):
        SitController(config).arm(0.0, HOME_Q, np.zeros(7))
