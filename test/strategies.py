"""Hypothesis strategies drawn from the accepted set (core.accepted_set, the sampler sit-sweep uses), so tests
follow the parameter table and every coupled check of it."""
import numpy as np
from hypothesis import strategies as st

from sit_controller.core.accepted_set import draw_accepted_gains
from sit_controller.core.input_bounds import barrier_authority_nm, barrier_room_nm
from sit_controller.core.parameters import coerced_parameters


def _admissible_values(seed: int) -> dict:
    """One draw of the whole accepted set on the table's defaults (core.accepted_set: the product's sampler, so the
    tests and sit-sweep draw from one definition of it)."""
    return draw_accepted_gains(np.random.default_rng(seed), {})


def inside_the_input_limits(values, fraction):
    """values with each G_i lowered where needed so that the barrier term takes at most `fraction` of the room
    input_bounds.barrier_room_nm leaves it (the input feasibility check), repeated while lowering the joint of
    max_i G_i / m_i raises c_max."""
    for _ in range(4):
        p = coerced_parameters(values)
        if p['task.space'] != 'joint':
            break
        barrier, room = barrier_authority_nm(p), barrier_room_nm(p)
        if np.all(barrier <= room):
            break
        values['gains.joint_scale'] = list(np.minimum(p['gains.joint_scale'],
                                                      fraction * room / (barrier / p['gains.joint_scale'])))
    return values


# any admissible gains and a prescribed time short enough to pass in a test
valid_gains = st.tuples(st.integers(0, 2**32 - 1).map(_admissible_values),
                        st.lists(st.floats(0.01, 10.0), min_size=1, max_size=1)).map(
    lambda pair: {**pair[0], 'tbg.T_s': pair[1]})


# declarations that leave only the sampled loop's checks binding (tests of the loop's math, not of the disturbance
# authority): no rated disturbance to hold, a wide reference margin, joints whose speed limit no push reaches
LOOP_CHECKS_ONLY = {'disturbance_estimate.max_nm': [0.0] * 7, 'constraints.reference_margin_rad': 0.5,
                    'limits.dq_max_rad_s': [10.0] * 7}
