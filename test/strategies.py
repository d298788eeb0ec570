"""Hypothesis strategies drawn from the parameter table itself, so tests follow its ranges."""
from hypothesis import strategies as st

from sit_controller.core.config import SPECS

LIVE_GAINS = ('gains.K', 'gains.rho', 'gains.omega', 'gains.alpha', 'gains.beta', 'gains.joint_scale',
              'barrier.min_margin_fraction', 'constraints.kappa', 'constraints.margin_c')


def _allowed_values(name: str):
    spec = SPECS[name]
    number = st.floats(spec.low, spec.high)
    if spec.kind == 'double':
        return number
    return st.lists(number, min_size=spec.length[0], max_size=spec.length[0])


# any valid gains (ranges from config.PARAMETERS) and a prescribed time short enough to pass in a test
valid_gains = st.fixed_dictionaries({
    **{name: _allowed_values(name) for name in LIVE_GAINS},
    'tbg.T_s': st.lists(st.floats(0.01, 10.0), min_size=1, max_size=1),
})
