"""The controller protocol, the named kernel arguments, the inertia floor behind the gain bound, and the
recovery summary keys."""
import numba
import numpy as np
import pytest

from sit_controller.core.baselines import BASELINES
from sit_controller.core.config import ControllerConfig
from sit_controller.core.constraints import ConstraintLaw
from sit_controller.core.controller import Controller
from sit_controller.core.law import SitController, sit_tick
from sit_controller.experiment.metrics import disturbance_end_s, recovery_summary
from sit_controller.experiment.recording import Recording
from sit_controller.models import HOME_Q, JOINT_INERTIA_FLOOR_KG_M2

HOLD = {'reference.type': 'hold', 'tbg.T_s': [0.5]}


@pytest.mark.parametrize('name', ['sit', 'pd', 'ctc'])
def test_law_and_baselines_satisfy_the_controller_protocol(name):
    factory = SitController if name == 'sit' else BASELINES[name]
    controller = factory(ControllerConfig.from_parameters(HOLD))
    assert isinstance(controller, Controller) and not controller.armed
    controller.arm(0.0, HOME_Q, np.zeros(7))
    assert controller.armed and controller.t_armed_s == 0.0
    for k in range(1, 30):
        u = controller.step(0.001 * k, HOME_Q + 0.05, np.zeros(7))
    assert u is controller.u and np.any(u != 0.0)
    controller.disarm()
    assert not controller.armed and np.all(controller.u == 0.0)


def test_kernel_parameter_groups_cannot_be_swapped():
    """The tick's parameters and its buffers are two records read by field name: passing one for the
    other, or another controller's record, does not compile (it used to be 30 interchangeable
    positional arrays: swapping q_min and q_max compiled and ran)."""
    c = SitController(ControllerConfig.from_parameters(HOLD))
    c.arm(0.0, HOME_Q, np.zeros(7))
    c.step(0.001, HOME_Q, np.zeros(7))
    task, tbg = c.task, c.tbg
    args = [0.002, 0.001, HOME_Q, np.zeros(7), task.stacked, c.reference.stacked, task.W, True, tbg.horizon_s,
            tbg.e0_stacked, tbg.r_stacked]
    with pytest.raises((numba.core.errors.TypingError, KeyError)):   # numba: no such field in the record
        sit_tick(*args, c.state, c.params)
    standalone = ConstraintLaw(*(np.ones(7) for _ in range(4)), 0.05, 0.01, 50.0)
    with pytest.raises((numba.core.errors.TypingError, KeyError)):
        sit_tick(*args, standalone.params, c.state)


def test_inertia_floor_is_the_model_armature_and_bounds_the_mass_matrix():
    """c_max relies on M(q) >= diag(JOINT_INERTIA_FLOOR_KG_M2) for every q."""
    import pinocchio

    from sit_controller.models import FR3_MJCF_PATH, Q_MAX_OFFICIAL_RAD, Q_MIN_OFFICIAL_RAD
    model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
    np.testing.assert_allclose(model.armature, JOINT_INERTIA_FLOOR_KG_M2)
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = pinocchio.crba(model, data, rng.uniform(Q_MIN_OFFICIAL_RAD, Q_MAX_OFFICIAL_RAD))
        m = np.triu(m) + np.triu(m, 1).T
        assert np.linalg.eigvalsh(m - np.diag(JOINT_INERTIA_FLOOR_KG_M2)).min() >= -1e-12


def _recording(t_s, error, extras):
    n = 1
    return Recording(t_s=t_s, series={'e': error.reshape(-1, n)}, q_min_rad=np.zeros(n), q_max_rad=np.ones(n),
                     dq_max_rad_s=np.ones(n), tau_max_nm=np.ones(n), omega=1.0, horizon_s=1.0, eps_bound=1.0,
                     extras=extras)


def test_recovery_summary_keys():
    t = np.arange(0, 5.0, 0.001)
    error = np.where((t > 2.0) & (t < 2.75), 0.5, 0.001)          # a push ending at 2.3 s, back at 2.75 s
    pulses = {'wrench_pulses': [{'start_s': 1.0, 'duration_s': 0.2}, {'start_s': 2.0, 'duration_s': 0.3}]}
    assert disturbance_end_s(pulses) == pytest.approx(2.3) and disturbance_end_s({}) is None
    summary = recovery_summary(_recording(t, error, {'disturbance_end_s': 2.3, 'replans': 2}), tolerance=0.01)
    assert summary['recovered_within_s'] == pytest.approx(0.45, abs=2e-3)
    assert summary['final_err'] == pytest.approx(0.001) and summary['replans'] == 2
    never = recovery_summary(_recording(t, np.where(t > 2.0, 0.5, 0.0), {'disturbance_end_s': 2.3}), 0.01)
    assert never['recovered_within_s'] is None and never['final_err'] == 0.5
