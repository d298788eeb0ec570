"""The node's arming rules (sit_controller.ros.decisions.arming) on the real law, without ROS: which arming is a
re-arming, what a disarm resets, and how the offline replay reads an arming from a log."""
import numpy as np
import pytest

from sit_controller.bag.controller_log import parameters_file
from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.models import HOME_Q
from sit_controller.paths import config_dir
from sit_controller.ros.decisions.arming import ArmingTracker

CONTROLLER_PARAMS = config_dir() / 'controller_joint_space.yaml'   # a quintic from HOME_Q
PERIOD_S = 0.001
DQ = np.zeros(7)


def running_law(ticks: int = 50) -> tuple[ArmingTracker, np.ndarray]:
    """A tracker whose law was armed off HOME_Q and stepped `ticks` times (its command non-zero); the q."""
    tracker = ArmingTracker(SitController(ControllerConfig.from_parameters(parameters_file(CONTROLLER_PARAMS))))
    q = np.array(HOME_Q) + 0.05
    tracker.arm(0.0, q, DQ)
    for k in range(ticks):
        tracker.law.step(k * PERIOD_S, q, DQ)
    assert np.any(tracker.law.u != 0.0)
    return tracker, q


def reference_start(law: SitController, t_s: float, q: np.ndarray) -> np.ndarray:
    """The reference position at the arming time (one step on the arming state)."""
    law.step(t_s, q, DQ)
    return law.reference.x.copy()


def test_the_first_arming_follows_the_configured_start():
    tracker = ArmingTracker(SitController(ControllerConfig.from_parameters(parameters_file(CONTROLLER_PARAMS))))
    assert not tracker.from_present
    tracker.arm(0.0, np.array(HOME_Q) + 0.05, DQ)
    assert tracker.armings == 1 and tracker.from_present
    np.testing.assert_allclose(reference_start(tracker.law, 0.0, np.array(HOME_Q) + 0.05), HOME_Q)


def test_a_later_arming_starts_the_reference_at_the_present_posture():
    tracker, q = running_law()
    present = q + 0.03
    tracker.arm(0.1, present, DQ)
    assert tracker.armings == 2
    np.testing.assert_allclose(reference_start(tracker.law, 0.1, present), present)


def test_a_refused_arming_does_not_count():
    tracker, q = running_law()
    unsafe = q.copy()
    unsafe[1] = tracker.law.config.limits.q_max_rad[1] + 0.1
    with pytest.raises(ConfigError, match='Assumption 2'):
        tracker.arm(0.1, unsafe, DQ)
    assert tracker.armings == 1


def test_disarm_leaves_the_law_disarmed_commanding_zero():
    tracker, _ = running_law()
    tracker.disarm()
    assert not tracker.law.armed and np.all(tracker.law.u == 0.0)


def test_an_arming_recorded_after_unanswered_states_starts_from_zero():
    tracker, q = running_law()
    tracker.arm_as_recorded(0.2, q, DQ, disarmed_before=True, u_before=tracker.law.u.copy())
    assert tracker.law.armed and tracker.armings == 2 and np.all(tracker.law.u == 0.0)


def test_an_arming_at_the_start_of_the_log_starts_from_zero_as_configured():
    tracker = ArmingTracker(SitController(ControllerConfig.from_parameters(parameters_file(CONTROLLER_PARAMS))))
    tracker.law.limiter.reset(np.full(7, 3.0))
    q = np.array(HOME_Q) + 0.05
    tracker.arm_as_recorded(0.0, q, DQ, disarmed_before=False, u_before=None)
    assert tracker.law.armed and np.all(tracker.law.u == 0.0)
    np.testing.assert_allclose(reference_start(tracker.law, 0.0, q), HOME_Q)


def test_a_rearm_while_armed_keeps_the_laws_own_last_command():
    tracker, q = running_law()
    own = tracker.law.u.copy()
    tracker.arm_as_recorded(0.2, q, DQ, disarmed_before=False, u_before=own + 1.0)
    assert tracker.armings == 2 and np.array_equal(tracker.law.u, own)


def test_a_rearm_in_a_log_that_began_while_the_node_was_armed_continues_from_the_recorded_command():
    tracker = ArmingTracker(SitController(ControllerConfig.from_parameters(parameters_file(CONTROLLER_PARAMS))))
    recorded_u = np.linspace(-2.0, 2.0, 7)
    tracker.arm_as_recorded(0.5, np.array(HOME_Q), DQ, disarmed_before=False, u_before=recorded_u)
    assert tracker.law.armed and np.array_equal(tracker.law.u, recorded_u)
