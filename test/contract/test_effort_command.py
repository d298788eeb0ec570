"""sit_controller.contract.effort_command: the forwarder's accept rule, the one the simulated forwarder
and the command guard judge by."""
import numpy as np
import pytest

from sit_controller.contract.effort_command import CommandFault, command_fault
from sit_controller.models import JOINT_NAMES

N = len(JOINT_NAMES)


@pytest.mark.parametrize('values', [np.zeros(N), np.full(N, -87.0), [0.5] * N])
def test_joint_count_finite_values_are_applied(values):
    assert command_fault(values, N) is None


@pytest.mark.parametrize('values', [None, np.zeros(N - 1), np.zeros(N + 1), []])
def test_an_unreadable_command_or_one_of_another_size_is_the_wrong_size(values):
    assert command_fault(values, N) is CommandFault.WRONG_SIZE


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_a_nan_or_an_infinity_is_non_finite(bad):
    values = np.zeros(N)
    values[3] = bad
    assert command_fault(values, N) is CommandFault.NON_FINITE


def test_the_size_is_judged_before_the_values():
    assert command_fault(np.full(N - 1, np.nan), N) is CommandFault.WRONG_SIZE


def test_a_read_only_view_is_judged_without_a_copy():
    values = np.frombuffer(np.full(N, 0.5).tobytes(), np.float64)
    assert not values.flags.writeable and command_fault(values, N) is None
