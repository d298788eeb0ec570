"""Paper case a in process: settles by T, inside every limit, no chattering, for 10/20/30 degrees."""
import json
import subprocess
import sys

import pytest

from sit_controller.paths import config_dir

SCENARIOS = config_dir() / 'experiments'


def run_experiment(tmp_path, scenario, *extra):
    out = tmp_path / scenario
    subprocess.run([sys.executable, '-m', 'sit_controller.experiment.cli', str(SCENARIOS / f'{scenario}.yaml'),
                    '--out', str(out), *extra], check=True, capture_output=True, cwd=out.parent)
    return out, json.loads((out / 'summary.json').read_text())


def assert_meets_case_a_bounds(summary):
    assert summary['settle_time_s'] is not None and summary['settle_time_s'] <= summary['T_s']
    assert summary['max_err_after_T'] <= 0.01
    assert summary['max_pos_violation_rad'] == 0.0
    assert summary['max_vel_violation_rad_s'] == 0.0
    assert summary['max_torque_ratio'] <= 1.0
    assert summary['max_torque_rate_nm_s'] <= 1000.0
    assert summary['barrier_breaches'] == 0
    assert summary['saturation_fraction_after_T'] < 0.05
    assert summary['rate_limited_fraction_after_T'] < 0.05


@pytest.mark.parametrize('scenario', ['joint_space', 'joint_space_payload'])
def test_sit_experiment_on_case_a_meets_the_bounds_writing_figures(tmp_path, scenario):
    out, summary = run_experiment(tmp_path, scenario)
    assert_meets_case_a_bounds(summary)
    assert summary['initial_err_norm'] > 1.3          # 30 degrees on each of 7 joints
    for figure in ('errors.png', 'torques.png', 'joints.png'):
        assert (out / figure).stat().st_size > 10_000


@pytest.mark.parametrize('offset_deg', [10.0, 20.0])
def test_settling_time_is_set_by_T_not_by_the_offset(tmp_path, offset_deg):
    _, summary = run_experiment(tmp_path, 'joint_space', '--initial-offset-deg', str(offset_deg), '--no-plots')
    assert_meets_case_a_bounds(summary)
    assert summary['initial_err_norm'] == pytest.approx(0.01745 * offset_deg * 7**0.5, rel=1e-3)
