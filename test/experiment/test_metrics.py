"""Summary metrics: per-task settle times, each task in its own unit against its own tolerance."""
import numpy as np
import pytest

from sit_controller.experiment.metrics import disturbance_end_s, recovery_summary, summarize, within_tolerance
from sit_controller.experiment.recording import Recording
from sit_controller.models import DQ_MAX_RAD_S, HOME_Q, Q_MAX_TIGHT_RAD, Q_MIN_TIGHT_RAD, TAU_MAX_NM

SLICES = {'position': (0, 3), 'posture': (3, 5), 'joints': (5, 7)}
TOLERANCES = {'position': 0.002, 'posture': 0.002, 'joints': 0.005}


def task_space_recording(position_settles_s=0.9, posture_settles_s=0.8):
    """3 s at 1 kHz, T = 1 s: position error 0.1 m until position_settles_s, then 1 mm; posture error
    0.05 until posture_settles_s, then 0; joints error 3 mrad throughout (below its 5 mrad)."""
    t = np.arange(3000) * 0.001
    e = np.zeros((t.size, 7))
    e[:, 0] = np.where(t < position_settles_s, 0.1, 0.001)
    e[:, 3] = np.where(t < posture_settles_s, 0.05, 0.0)
    e[:, 5] = 0.003
    series = {'e': e, 'q': np.tile(HOME_Q, (t.size, 1)), 'dq': np.zeros((t.size, 7)), 'u': np.zeros((t.size, 7)),
              'zeta_norm': np.zeros(t.size), **{k: np.zeros(t.size, dtype=bool)
                                                for k in ('saturated', 'rate_limited', 'breach')}}
    return Recording(t_s=t, series=series, q_min_rad=Q_MIN_TIGHT_RAD, q_max_rad=Q_MAX_TIGHT_RAD,
                     dq_max_rad_s=DQ_MAX_RAD_S, tau_max_nm=TAU_MAX_NM, omega=0.5, horizon_s=1.0, eps_bound=0.1,
                     error_unit='task', task_slices=SLICES)


def test_task_space_settle_is_the_last_task_settle_each_in_its_own_unit():
    rec = task_space_recording()
    summary = summarize(rec, scenario='s', controller='c', tolerance=TOLERANCES, wall_time_s=0.0)
    assert summary['settle_time_s_per_task'] == pytest.approx({'position': 0.9, 'posture': 0.8, 'joints': 0.0})
    assert summary['settle_time_s'] == pytest.approx(0.9)
    # the stacked norm (m and rad mixed, 3.2e-3) never gets below the 2 mm of the position task
    assert summary['max_err_after_T'] == pytest.approx(np.hypot(0.001, 0.003))
    assert summary['max_err_after_T_per_task'] == pytest.approx({'position': 0.001, 'posture': 0.0, 'joints': 0.003})
    assert summary['max_pos_err_after_T_m'] == pytest.approx(0.001)
    assert summary['unit_per_task'] == {'position': 'm', 'posture': '1', 'joints': 'rad'}
    assert summary['tolerance_per_task'] == TOLERANCES


def test_one_tolerance_applies_to_every_task():
    summary = summarize(task_space_recording(), scenario='s', controller='c', tolerance=0.002, wall_time_s=0.0)
    assert summary['tolerance_per_task'] == {'position': 0.002, 'posture': 0.002, 'joints': 0.002}


def test_a_task_that_never_settles_makes_settle_none():
    summary = summarize(task_space_recording(), scenario='s', controller='c', tolerance=0.002, wall_time_s=0.0)
    assert summary['settle_time_s_per_task']['joints'] is None        # 3 mrad > 2 mrad throughout
    assert summary['settle_time_s'] is None


def test_within_tolerance_is_every_task_inside_its_tolerance():
    inside = within_tolerance(task_space_recording(), TOLERANCES)
    assert not inside[:900].any() and inside[900:].all()


def test_a_tolerance_mapping_must_name_every_task():
    with pytest.raises(ValueError, match='joints'):
        summarize(task_space_recording(), scenario='s', controller='c',
                  tolerance={'position': 0.002, 'posture': 0.002}, wall_time_s=0.0)


def _one_joint_recording(t_s, error, extras):
    n = 1
    return Recording(t_s=t_s, series={'e': error.reshape(-1, n)}, q_min_rad=np.zeros(n), q_max_rad=np.ones(n),
                     dq_max_rad_s=np.ones(n), tau_max_nm=np.ones(n), omega=1.0, horizon_s=1.0, eps_bound=1.0,
                     extras=extras)


T_RECOVERY = np.arange(0, 5.0, 0.001)


def test_disturbance_end_is_the_end_of_the_last_pulse():
    pulses = {'wrench_pulses': [{'start_s': 1.0, 'duration_s': 0.2}, {'start_s': 2.0, 'duration_s': 0.3}]}
    assert disturbance_end_s(pulses) == pytest.approx(2.3) and disturbance_end_s({}) is None


def test_recovery_time_counts_from_the_disturbance_end_to_back_within_tolerance():
    error = np.where((T_RECOVERY > 2.0) & (T_RECOVERY < 2.75), 0.5, 0.001)     # back at 2.75 s
    summary = recovery_summary(_one_joint_recording(T_RECOVERY, error, {'disturbance_end_s': 2.3, 'replans': 2}),
                               tolerance=0.01)
    assert summary['recovered_within_s'] == pytest.approx(0.45, abs=2e-3)
    assert summary['final_err'] == pytest.approx(0.001) and summary['replans'] == 2


def test_an_error_never_back_within_tolerance_has_no_recovery_time():
    never = recovery_summary(_one_joint_recording(T_RECOVERY, np.where(T_RECOVERY > 2.0, 0.5, 0.0),
                                                  {'disturbance_end_s': 2.3}), 0.01)
    assert never['recovered_within_s'] is None and never['final_err'] == 0.5


def test_rate_limited_fraction_before_T_counts_only_the_ticks_before_the_horizon():
    rec = task_space_recording()
    rec.series['rate_limited'][:100] = True                 # 100 of the 1000 ticks before T = 1 s
    rec.series['rate_limited'][2500:] = True                # 500 of the 2000 after
    summary = summarize(rec, scenario='s', controller='c', tolerance=TOLERANCES, wall_time_s=0.0)
    assert summary['rate_limited_fraction_before_T'] == pytest.approx(0.1)
    assert summary['rate_limited_fraction_after_T'] == pytest.approx(0.25)


def test_torque_rate_per_term_gives_each_law_terms_peak_rate():
    """tau = barrier + d_hat + feedforward: each term's peak rate (Nm/s), the first tick against zero."""
    rec = task_space_recording()
    ticks = rec.t_s.size
    feedforward = np.zeros((ticks, 7))
    feedforward[:, 2] = np.minimum(np.arange(ticks) * 0.05, 1.0)      # a 50 Nm/s ramp to 1 Nm
    d_hat = np.zeros((ticks, 7))
    d_hat[:, 1] = np.arange(ticks) * 0.002                             # 2 Nm/s
    barrier = np.zeros((ticks, 7))
    barrier[1500:, 4] = 0.3                                            # one 0.3 Nm step: 300 Nm/s
    rec.series.update(d_hat=d_hat, feedforward=feedforward, tau=barrier + d_hat + feedforward)
    summary = summarize(rec, scenario='s', controller='c', tolerance=TOLERANCES, wall_time_s=0.0)
    assert summary['max_torque_rate_per_term_nm_s'] == pytest.approx(
        {'barrier': 300.0, 'estimate': 2.0, 'feedforward': 50.0})


def test_torque_rate_per_term_is_absent_for_a_controller_without_the_terms():
    rec = task_space_recording()
    rec.series.update(d_hat=np.full((rec.t_s.size, 7), np.nan), feedforward=np.full((rec.t_s.size, 7), np.nan),
                      tau=np.zeros((rec.t_s.size, 7)))
    summary = summarize(rec, scenario='s', controller='pd', tolerance=TOLERANCES, wall_time_s=0.0)
    assert 'max_torque_rate_per_term_nm_s' not in summary
