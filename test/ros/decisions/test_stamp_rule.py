"""ros.decisions.stamp_rule: each outcome of a well-formed state's stamp, and what is held for each."""
import math

import numpy as np
import pytest

from sit_controller.ros.decisions import stamp_rule
from sit_controller.ros.decisions.stamp_rule import (
    ACCEPTED,
    ACCEPTED_WITH_UNKNOWN_NAMES,
    FAULT_LATCHED,
    GATHERED,
    HELD,
    LAST_UNSAFE,
    MAX_GAP_S,
    NOT_NEWER,
    OUTSIDE_SAFE_SET,
    STAMP_BACKWARDS,
    STAMP_JUMP,
    T_LAST_S,
    UNKNOWN_NAMES,
    take_state,
)

LAST_S, GAP_S = 10.0, 0.125      # binary-exact stamps


def judgement(unknown_names: bool = True):
    record = np.zeros(stamp_rule.RECORD_SIZE)
    record[T_LAST_S], record[MAX_GAP_S], record[UNKNOWN_NAMES] = LAST_S, GAP_S, unknown_names
    rows = np.zeros((4, 2, 7))
    rows[GATHERED] = np.arange(14.0).reshape(2, 7)
    return record, rows


@pytest.mark.parametrize(('stamp_s', 'outside', 'latched', 'outcome'), [
    (LAST_S, False, False, NOT_NEWER),
    (LAST_S - 0.001, False, False, STAMP_BACKWARDS),
    (LAST_S - 0.001, True, True, STAMP_BACKWARDS),          # the stamp first: an old state is not used at all
    (LAST_S + 0.001, True, True, OUTSIDE_SAFE_SET),         # then the safe set, before the latch
    (LAST_S + 0.001, False, True, FAULT_LATCHED),
    (LAST_S + 0.25, False, False, STAMP_JUMP),
    (LAST_S + GAP_S, False, False, ACCEPTED),               # a gap of exactly max_gap_s is no jump
])
def test_each_outcome_holds_the_state_only_when_it_is_used(stamp_s, outside, latched, outcome):
    record, rows = judgement()
    assert take_state(stamp_s, record, outside, latched, rows) == outcome
    used = outcome >= OUTSIDE_SAFE_SET
    np.testing.assert_array_equal(rows[HELD], rows[GATHERED] if used else 0.0)
    assert record[T_LAST_S] == (stamp_s if used else LAST_S)
    assert record[LAST_UNSAFE] == (outcome == OUTSIDE_SAFE_SET)
    assert record[ACCEPTED_WITH_UNKNOWN_NAMES] == (outcome == ACCEPTED)


def test_the_first_state_is_no_jump_whatever_its_stamp():
    record, rows = judgement(unknown_names=False)
    record[T_LAST_S] = -math.inf
    assert take_state(1e9, record, False, False, rows) == ACCEPTED
    assert record[ACCEPTED_WITH_UNKNOWN_NAMES] == 0.0
