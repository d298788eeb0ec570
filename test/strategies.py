"""Hypothesis strategies drawn from the parameter table and its admissible set (gain_bounds.check_admissible_gains),
so tests follow both."""
import numpy as np
from hypothesis import strategies as st

from sit_controller.core.config import ControllerConfig
from sit_controller.core.gain_bounds import (
    EPS_SAMPLES_MIN,
    FEEDFORWARD_RATE_SHARE_MAX,
    SLACK_STEP_MAX,
    estimate_rate_max,
    rho_bounds,
    sampled_gain_max,
    sliding_gain_max,
)
from sit_controller.core.input_bounds import INPUT_MARGIN_FRACTION, largest_input_nm
from sit_controller.core.law_tick import FEEDFORWARD_TRANSITION_S
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS, coerced_parameters
from sit_controller.models import TAU_MAX_NM
from sit_controller.models.rated_payload import coulomb_friction_nm

LIVE_GAINS = ('gains.K', 'gains.rho', 'gains.omega', 'gains.alpha', 'gains.beta', 'gains.joint_scale',
              'barrier.min_margin_fraction', 'constraints.kappa', 'constraints.margin_c', 'filter.cutoff_hz',
              'disturbance_estimate.rate', 'disturbance_estimate.max_nm')
PERIOD_S = SPECS['control_period_s'].default
# the friction feed-forward up to the friction the plant has (the model file's): more pushes the arm with a law
# whose feedback gain is drawn near zero; and within check_feedforward_rate's bound
COULOMB_MAX_NM = np.minimum(coulomb_friction_nm(), FEEDFORWARD_RATE_SHARE_MAX * FEEDFORWARD_TRANSITION_S
                            * np.asarray(SPECS['limits.dtau_max_nm_s'].default))
OMEGA_MAX = 4.0     # drawn omegas: past a few, the input check leaves no G that the rho range admits
CUTOFF_MIN_HZ = 80.0   # drawn cutoffs: with the rate limiter's lag in series, lower ones leave no rho at K ~ 25


def _floats(name: str, high: float | None = None):
    spec = SPECS[name]
    return st.floats(spec.low, spec.high if high is None else min(high, spec.high))


def _per_joint(name: str, high: float | None = None):
    return st.lists(_floats(name, high), min_size=7, max_size=7)


@st.composite
def _admissible(draw):
    """Every live gain in its range (joint_scale: _joint_scale), then rho in its sampled-data range
    (gain_bounds.rho_bounds) for the drawn omega, K, filter and joint_scale, G lowered to the input check's bound
    (inside_the_input_limits) and rho placed again, then the disturbance estimate off or its rate at a fraction
    of its bound (gain_bounds.estimate_rate_max) for those (the cross-parameter limits that couple them)."""
    coulomb = [draw(st.floats(0.0, float(bound))) for bound in COULOMB_MAX_NM]
    k_sliding_max = sliding_gain_max(PERIOD_S, SPECS['limits.tau_max_nm'].default,
                                     SPECS['limits.dtau_max_nm_s'].default,
                                     SPECS['limits.worst_case_delay_ticks'].default, coulomb)
    values = {
        'friction.coulomb_nm': coulomb,
        'gains.K': draw(_per_joint('gains.K', min(1.0 / (EPS_SAMPLES_MIN * PERIOD_S), k_sliding_max))),
        'gains.omega': draw(_floats('gains.omega', OMEGA_MAX)),
        'gains.alpha': draw(_floats('gains.alpha')),
        'gains.beta': draw(_floats('gains.beta', SLACK_STEP_MAX / PERIOD_S)),
        'gains.joint_scale': _joint_scale(draw),
        'barrier.min_margin_fraction': draw(_floats('barrier.min_margin_fraction')),
        'constraints.kappa': draw(_per_joint('constraints.kappa')),
        'constraints.margin_c': draw(_floats('constraints.margin_c')),
        'filter.cutoff_hz': draw(st.just(0.0) | st.floats(CUTOFF_MIN_HZ, 500.0)),
    }
    values['disturbance_estimate.max_nm'] = draw(st.just([]) | st.tuples(*(
        st.floats(0.0, 0.5 * (1.0 - INPUT_MARGIN_FRACTION) * tau) for tau in TAU_MAX_NM)).map(list))
    estimate_share = draw(st.just(0.0) | st.floats(0.0, 0.999))
    rho_share, barrier_share = draw(st.floats(0.0, 1.0)), draw(st.floats(0.5, 0.999))
    defaults = {name: spec.default for name, spec in SPECS.items()}
    spec = SPECS['gains.rho']
    # on (its range counted, c_max at its largest: the estimate's rate near 0) or off, for the input check
    values['disturbance_estimate.rate'] = 1e-9 if estimate_share else 0.0
    for _ in range(3):       # G lowered to the input check's bound moves rho's range: place rho in it again
        rho_min, rho_max = rho_bounds({**defaults, **values, 'gains.rho': 1.0})
        values['gains.rho'] = min(max(rho_min + (0.01 + 0.98 * rho_share) * (rho_max - rho_min), spec.low), spec.high)
        scale = list(values['gains.joint_scale'])
        values = inside_the_input_limits(values, barrier_share)
        if values['gains.joint_scale'] == scale:
            break
    rate_max = min(estimate_rate_max({**defaults, **values, 'disturbance_estimate.rate': 0.0}),
                   SPECS['disturbance_estimate.rate'].high)
    values['disturbance_estimate.rate'] = estimate_share * rate_max
    return values


def _joint_scale(draw) -> list[float]:
    """G_i = g s_i tau_max_i / max tau_max: a level g over two decades and a shape s_i within a factor 4 of the
    torque limits' ratio (a spread the sampled loop's mode range leaves room for; a smaller level moves rho's range
    past its table bound)."""
    level = draw(st.floats(0.1, 10.0))
    return [min(max(level * draw(st.floats(0.25, 4.0)) * tau / float(max(TAU_MAX_NM)), SPECS['gains.joint_scale'].low),
                SPECS['gains.joint_scale'].high) for tau in TAU_MAX_NM]


def inside_the_input_limits(values, fraction):
    """values with each G_i lowered where needed so that the barrier term takes at most `fraction` of the room
    input_bounds.largest_input_nm leaves it (the input feasibility check), repeated while lowering the joint of
    max_i G_i / m_i raises c_max."""
    for _ in range(4):
        p = coerced_parameters(values)
        if p['task.space'] != 'joint':
            break
        barrier = sampled_gain_max(p) * p['gains.joint_scale'] * p['gains.omega']
        room = (1.0 - INPUT_MARGIN_FRACTION) * TAU_MAX_NM - (largest_input_nm(p) - barrier)
        if np.all(barrier <= room):
            break
        values['gains.joint_scale'] = list(np.minimum(p['gains.joint_scale'],
                                                      fraction * room / (barrier / p['gains.joint_scale'])))
    return values


def _fits(values) -> bool:
    """False for the few draws the admissible set refuses (rho's range floor 1e-6 above its bound, or the
    bound's bisection tolerance)."""
    try:
        ControllerConfig.from_parameters(values)
    except ConfigError:
        return False
    return True


# any admissible gains and a prescribed time short enough to pass in a test
valid_gains = st.tuples(_admissible().filter(_fits), st.lists(st.floats(0.01, 10.0), min_size=1, max_size=1)).map(
    lambda pair: {**pair[0], 'tbg.T_s': pair[1]})
