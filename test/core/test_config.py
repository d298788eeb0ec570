"""Configuration validation: every error names the field, the value and what is allowed."""
import numpy as np
import pytest

from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import PARAMETERS


def test_the_defaults_build_a_typed_config():
    config = ControllerConfig.from_parameters()
    assert config.joint_names[0] == 'fr3_joint1'
    assert config.limits.tau_max_nm.shape == (7,)
    assert all(spec.description for spec in PARAMETERS)


@pytest.mark.parametrize('name, value, fragment', [
    ('gains.rho', -1.0, '[1e-06, 10000.0]'),
    ('gains.rho', 'big', 'double'),
    ('gains.rho', float('nan'), 'double'),
    ('gains.K', [1.0] * 6, 'length 7'),
    ('gains.K', [1.0] * 6 + [0.0], '[0.1, 500.0]'),
    ('reference.type', 'spline', 'quintic, hold'),
    ('tbg.T_s', [0.0], '[0.01, 3600.0]'),
    ('gains.omega', True, 'double'),
])
def test_a_bad_value_error_names_the_field_with_its_allowed_values(name, value, fragment):
    with pytest.raises(ConfigError) as info:
        ControllerConfig.from_parameters({name: value})
    assert info.value.field == name
    assert name in str(info.value) and fragment in str(info.value)


def test_unknown_key_suggests_the_right_one():
    with pytest.raises(ConfigError, match="did you mean 'gains.omega'"):
        ControllerConfig.from_parameters({'gains.omgea': 1.0})


def test_inconsistent_limits_are_refused():
    q_min = list(ControllerConfig.from_parameters().limits.q_max_rad)
    with pytest.raises(ConfigError, match=r'limits.q_min_rad\[0\]'):
        ControllerConfig.from_parameters({'limits.q_min_rad': q_min})


def test_reference_outside_limits_is_refused():
    goal = [0.0, -0.8, 0.0, 0.5, 0.0, 1.6, 0.8]      # joint 4 above its upper limit
    with pytest.raises(ConfigError, match=r'reference.goal_rad\[3\]'):
        ControllerConfig.from_parameters({'reference.goal_rad': goal})


def test_theorem_bound():
    config = ControllerConfig.from_parameters({'gains.K': [20.0] * 6 + [25.0], 'gains.omega': 0.55})
    assert config.theorem_error_bound() == pytest.approx(np.sqrt((0.55 / 20) ** 2 + 0.55**2 * (1 + 25 / 20) ** 2))
