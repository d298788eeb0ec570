"""controller_manager's switch rules (sim_bridge.controller_manager) without ROS: Jazzy's
switch_controller for configured controllers, strictness, unknown names, no-op switches."""
import pytest

from sim_bridge.controller_manager import (
    AUTO,
    BEST_EFFORT,
    FORCE_AUTO,
    NOTHING_TO_SWITCH,
    STRICT,
    SwitchPlan,
    effective_strictness,
    effort_interfaces,
    plan_switch,
)

NAME = 'effort_controller'


def test_deactivating_an_active_controller_is_planned():
    assert plan_switch({NAME: True}, [], [NAME], STRICT) == SwitchPlan(True, '', deactivate=(NAME,))


def test_activating_an_inactive_controller_is_planned():
    assert plan_switch({NAME: False}, [NAME], [], STRICT) == SwitchPlan(True, '', activate=(NAME,))


def test_a_request_naming_the_controller_on_both_sides_restarts_it():
    assert plan_switch({NAME: True}, [NAME], [NAME], STRICT) == SwitchPlan(True, '', (NAME,), (NAME,))


@pytest.mark.parametrize('strictness', [0, BEST_EFFORT, AUTO, FORCE_AUTO, 99])
def test_everything_but_strict_is_best_effort(strictness):
    assert effective_strictness(strictness) == BEST_EFFORT
    assert effective_strictness(STRICT) == STRICT


def test_an_unknown_controller_under_strict_refuses_the_whole_switch():
    plan = plan_switch({NAME: True}, [], [NAME, 'other'], STRICT)
    assert not plan.ok and plan.deactivate == () and plan.activate == ()
    assert plan.message == ("Could not deactivate controller with name 'other' because no controller with "
                            'this name exists')
    assert not plan_switch({NAME: False}, ['other', NAME], [], STRICT).ok


def test_best_effort_skips_an_unknown_name_unless_the_list_ends_on_one_with_nothing_known_before():
    assert plan_switch({NAME: True}, [], ['other', NAME], BEST_EFFORT) == SwitchPlan(True, '', deactivate=(NAME,))
    assert plan_switch({NAME: True}, [], [NAME, 'other'], BEST_EFFORT) == SwitchPlan(True, '', deactivate=(NAME,))
    plan = plan_switch({NAME: True}, ['other'], [], BEST_EFFORT)
    assert not plan.ok and 'activate' in plan.message and "'other'" in plan.message


def test_switching_to_the_present_state_is_an_error_under_strict():
    plan = plan_switch({NAME: True}, [NAME], [], STRICT)
    assert plan == SwitchPlan(False, f"Controller with name '{NAME}' is already active.")
    plan = plan_switch({NAME: False}, [], [NAME], STRICT)
    assert plan == SwitchPlan(False, f"Controller with name '{NAME}' can not be deactivated since it is not active.")


def test_switching_to_the_present_state_is_a_no_op_under_best_effort():
    assert plan_switch({NAME: True}, [NAME], [], BEST_EFFORT) == SwitchPlan(True, NOTHING_TO_SWITCH)
    assert plan_switch({NAME: False}, [], [NAME], 0) == SwitchPlan(True, NOTHING_TO_SWITCH)


def test_an_empty_request_has_nothing_to_switch():
    assert plan_switch({NAME: False}, [], [], STRICT) == SwitchPlan(True, NOTHING_TO_SWITCH)


def test_effort_interfaces_are_one_per_joint():
    assert effort_interfaces(['left_fr3_joint1', 'left_fr3_joint2']) == ['left_fr3_joint1/effort',
                                                                         'left_fr3_joint2/effort']
