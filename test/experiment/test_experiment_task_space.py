"""Paper cases b and c in process, and sit-compare on case a (1 kg payload) and case b, from the same runs."""
import dataclasses
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sit_controller.core.law_tick import feedforward_rate_nm_s
from sit_controller.experiment import compare
from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.scenario import load_scenario
from sit_controller.paths import config_dir

SCENARIOS = config_dir() / 'experiments'
RATE_LIMIT_NM_S = 1000.0 + 1e-6    # the limiter's 1 Nm per 1 ms tick, up to float rounding


@pytest.fixture(scope='module')
def comparison(tmp_path_factory):
    out = tmp_path_factory.mktemp('compare')
    assert compare.main([str(SCENARIOS / 'joint_space_payload.yaml'), str(SCENARIOS / 'task_space.yaml'),
                         '--out', str(out)]) == 0
    return out, json.loads((out / 'comparison.json').read_text())


def assert_within_limits(summary):
    assert summary['max_pos_violation_rad'] == 0.0
    assert summary['max_vel_violation_rad_s'] == 0.0
    assert summary['max_torque_ratio'] <= 1.0
    assert summary['max_torque_rate_nm_s'] <= RATE_LIMIT_NM_S
    assert summary['barrier_breaches'] == 0


def test_case_b_sit_meets_the_bounds(comparison):
    summary = comparison[1]['results']['task_space']['sit']
    assert summary['initial_err_norm'] == pytest.approx(0.26, abs=1e-6)      # the 0.26 m offset
    assert summary['T_s'] == 1.5
    assert summary['max_pos_err_after_T_m'] <= 0.002
    assert summary['max_posture_err_after_T'] <= 0.01
    assert_within_limits(summary)


def test_case_b_sit_asks_no_torque_step_the_robot_must_rate_limit(comparison):
    """Case b undisturbed: the law's rate stays below half the robot's limit and no larger than the
    baselines' largest, the limiter never acts before T, and the feed-forward moves at most f_c / t_f."""
    results = comparison[1]['results']['task_space']
    summary = results['sit']
    assert summary['max_torque_rate_nm_s'] < 0.5 * RATE_LIMIT_NM_S
    assert summary['max_torque_rate_nm_s'] <= max(results['pd']['max_torque_rate_nm_s'],
                                                  results['ctc']['max_torque_rate_nm_s'])
    assert summary['rate_limited_fraction_before_T'] == 0.0
    coulomb = load_scenario(SCENARIOS / 'task_space.yaml').controller_config().parameters['friction.coulomb_nm']
    rates = summary['max_torque_rate_per_term_nm_s']
    assert 0.0 < rates['feedforward'] <= float(np.max(feedforward_rate_nm_s(coulomb))) * (1 + 1e-9)


def test_case_b_settles_per_task_each_in_its_own_unit(comparison):
    """The position (m) and joints (rad) tasks each settle by T = 1.5 s against their own tolerance; the
    headline is the last of them (the norm of the stacked m and rad error said 6.01 s). The posture task,
    with the shipped disturbance estimate on, within 20 % of the law without it (the estimate's slow mode
    after a transient: docs/theory-task-space.md), measured here in the same process."""
    summary = comparison[1]['results']['task_space']['sit']
    per_task = summary['settle_time_s_per_task']
    assert set(per_task) == {'position', 'posture', 'joints'}
    assert summary['unit_per_task'] == {'position': 'm', 'posture': '1', 'joints': 'rad'}
    assert summary['settle_time_s'] == max(per_task.values())
    assert per_task['position'] <= summary['T_s'] and per_task['joints'] <= summary['T_s']
    scenario = load_scenario(SCENARIOS / 'task_space.yaml')
    assert scenario.controller_parameters['disturbance_estimate.rate'] > 0.0        # on as shipped
    without = dataclasses.replace(scenario, controller_parameters={**scenario.controller_parameters,
                                                                   'disturbance_estimate.rate': 0.0})
    recording, wall_time_s = run_in_process(without)
    alone = summarize(recording, scenario='b', controller='sit', tolerance=scenario.tolerance, wall_time_s=wall_time_s)
    assert alone['settle_time_s'] <= alone['T_s']
    assert summary['settle_time_s'] <= 1.2 * alone['settle_time_s']


def test_compare_document_has_a_summary_per_controller_of_each_scenario(comparison):
    _, document = comparison
    assert set(document['results']) == {'joint_space_payload', 'task_space'}
    assert set(document['results']['joint_space_payload']) == {'sit', 'pd', 'ctc'}     # osc: task space only
    assert set(document['results']['task_space']) == {'sit', 'pd', 'ctc', 'osc'}
    for summary in document['results']['task_space'].values():
        assert {'max_pos_err_after_T_m', 'max_posture_err_after_T', 'settle_time_s',
                'max_err_after_T', 'max_torque_rate_nm_s', 'barrier_breaches'} <= set(summary)


def test_compare_provenance_names_the_checkouts_commit(comparison):
    """The commit is git's HEAD of the source tree, and None outside a git checkout (an archive)."""
    _, document = comparison
    root = Path(compare.__file__).resolve().parents[2]
    head = subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=root, capture_output=True, text=True, check=False)
    assert document['provenance']['commit'] == (head.stdout.strip() if head.returncode == 0 else None)


def test_compare_provenance_names_the_command(comparison):
    _, document = comparison
    assert document['provenance']['command'].startswith('sit-compare')


def test_compare_writes_the_figures_of_each_scenario(comparison):
    out, _ = comparison
    for name in ('joint_space_payload_errors.png', 'joint_space_payload_sit_joints.png',
                 'joint_space_payload_sit_torques.png', 'task_space_errors.png', 'task_space_path.png',
                 'task_space_osc_torques.png'):
        assert (out / name).stat().st_size > 10_000


def test_case_a_payload_table_shows_where_the_baselines_settle(comparison):
    out, document = comparison
    runs = document['results']['joint_space_payload']
    sit = runs['sit']
    assert sit['settle_time_s'] is not None and sit['settle_time_s'] <= sit['T_s']
    assert_within_limits(sit)
    table = (out / 'comparison.md').read_text()
    header = next(line for line in table.splitlines() if line.startswith('| scenario |'))
    titles = [c.strip() for c in header.strip('|').split('|')]
    for name in ('pd', 'ctc'):
        summary = runs[name]
        row = next(line for line in table.splitlines() if line.startswith(f'| joint_space_payload | {name} |'))
        cells = dict(zip(titles, (c.strip() for c in row.strip('|').split('|')), strict=True))
        settle = 'never' if summary['settle_time_s'] is None else f'{summary["settle_time_s"]:.3f}'
        assert cells['settle [s]'] == settle
        assert cells['settle pos / posture / joints [s]'] == '-'           # joint space: one task
        assert cells['max joint err after T [rad]'] == f'{summary["max_err_after_T"]:.3g}'
        assert cells['q violation [rad]'] == f'{summary["max_pos_violation_rad"]:.3g}'
        assert cells['dq violation [rad/s]'] == f'{summary["max_vel_violation_rad_s"]:.3g}'
    task_row = next(line for line in table.splitlines() if line.startswith('| task_space | sit |'))
    per_task = document['results']['task_space']['sit']['settle_time_s_per_task']
    assert ' / '.join(f'{per_task[k]:.3f}' for k in ('position', 'posture', 'joints')) in task_row


def test_baselines_track_the_laws_path_inside_every_limit(comparison):
    """pd and ctc get the law's own TBG path (not a 30 degree or 0.26 m step), integral action and a
    friction feed-forward: no limit crossed, unsaturated after T, settled by T in case a (when
    stepped, pd went into a rate-limited limit cycle at 44 rad/s and ctc ended 0.07 rad off)."""
    _, document = comparison
    for name in ('pd', 'ctc'):
        summary = document['results']['joint_space_payload'][name]
        assert summary['max_pos_violation_rad'] == 0.0 and summary['max_vel_violation_rad_s'] == 0.0, name
        assert summary['saturation_fraction_after_T'] == 0.0, name
        assert summary['settle_time_s'] is not None and summary['settle_time_s'] <= summary['T_s'], name
        assert summary['max_err_after_T'] < 0.002, name
    for name in ('pd', 'ctc', 'osc'):
        summary = document['results']['task_space'][name]
        assert summary['max_pos_violation_rad'] == 0.0 and summary['max_vel_violation_rad_s'] == 0.0, name
        assert summary['saturation_fraction_after_T'] == 0.0, name
        assert summary['max_pos_err_after_T_m'] < 0.002, name


@pytest.mark.parametrize('load', ['0p5', '1'])
def test_case_c_holds_the_flange_through_the_slack_to_tight_transition(load):
    scenario = load_scenario(SCENARIOS / f'task_space_suspended_{load}kg.yaml')
    recording, wall_time_s = run_in_process(scenario)
    summary = summarize(recording, scenario=scenario.name, controller='sit', tolerance=scenario.tolerance,
                        wall_time_s=wall_time_s)
    tension = recording['cable_tension_n']
    assert summary['cable_initially_slack'] and tension[0] == 0.0
    assert summary['cable_tight_time_s'] is not None and 0.0 < summary['cable_tight_time_s'] < summary['T_s']
    weight_n = {'0p5': 0.5, '1': 1.0}[load] * 9.81
    assert np.median(tension[recording.t_s >= summary['T_s']]) == pytest.approx(weight_n, rel=0.2)
    assert summary['max_pos_err_after_T_m'] < 0.005
    assert_within_limits(summary)


def test_compare_progress_is_silent_when_stderr_is_not_a_terminal(tmp_path, capsys):
    assert compare.main([str(SCENARIOS / 'joint_space.yaml'), '--controllers', 'sit', '--no-plots',
                         '--out', str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert err == '' and '| joint_space | sit |' in out
