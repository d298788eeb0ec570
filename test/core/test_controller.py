"""core.controller: the Controller protocol the law and the baselines satisfy."""
import numpy as np
import pytest

from sit_controller.core.baselines import BASELINES
from sit_controller.core.config import ControllerConfig
from sit_controller.core.controller import Controller
from sit_controller.core.law import SitController
from sit_controller.models import HOME_Q

HOLD = {'reference.type': 'hold', 'tbg.T_s': [0.5]}


def _controller(name: str):
    factory = SitController if name == 'sit' else BASELINES[name]
    return factory(ControllerConfig.from_parameters(HOLD))


@pytest.mark.parametrize('name', ['sit', 'pd', 'ctc'])
def test_each_controller_is_a_controller_that_starts_disarmed(name):
    controller = _controller(name)
    assert isinstance(controller, Controller) and not controller.armed


@pytest.mark.parametrize('name', ['sit', 'pd', 'ctc'])
def test_arm_records_the_arming_time(name):
    controller = _controller(name)
    controller.arm(0.0, HOME_Q, np.zeros(7))
    assert controller.armed and controller.t_armed_s == 0.0


@pytest.mark.parametrize('name', ['sit', 'pd', 'ctc'])
def test_step_returns_the_command_buffer_u(name):
    controller = _controller(name)
    controller.arm(0.0, HOME_Q, np.zeros(7))
    for k in range(1, 30):
        u = controller.step(0.001 * k, HOME_Q + 0.05, np.zeros(7))
    assert u is controller.u and np.any(u != 0.0)


@pytest.mark.parametrize('name', ['sit', 'pd', 'ctc'])
def test_disarm_zeroes_the_command(name):
    controller = _controller(name)
    controller.arm(0.0, HOME_Q, np.zeros(7))
    for k in range(1, 30):
        controller.step(0.001 * k, HOME_Q + 0.05, np.zeros(7))
    controller.disarm()
    assert not controller.armed and np.all(controller.u == 0.0)
