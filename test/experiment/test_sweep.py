"""sit-sweep: sweep files, the verdict, the Parquet store, a real 2-process LocalCluster, SIGKILL and resume."""
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from sit_controller.core.accepted_set import draw_accepted_gains
from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.sweep import Verdict, load_sweep
from sit_controller.experiment.sweep_cli import execute_run, main
from sit_controller.experiment.sweep_store import ResultStore

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / 'config' / 'experiments' / 'joint_space.yaml'
# case a, shortened: 10 degrees off, T = 0.4 s, 0.6 s long (a run is a few hundredths of a second)
# the estimate's rate inside its bound down to rho = 1 (gain_bounds.estimate_rate_max: 0.2 1/s at K = 25)
SHORT = {'scenario': {'duration_s': 0.6, 'initial_offset_deg': 10.0},
         'controller': {'parameters': {'tbg': {'T_s': [0.4]}, 'disturbance_estimate': {'rate': 0.15}}}}
VERDICT = {'settle_by_s': 'T', 'max_err_after_T': 'tolerance', 'max_pos_violation_rad': 0.0,
           'max_vel_violation_rad_s': 0.0}


def write_sweep(tmp_path: Path, axes: list, *, name='small', overrides=SHORT, verdict=VERDICT, **settings) -> Path:
    document = {'sweep': {'base': str(BASE), 'scaling_runs': 0, **settings}, 'overrides': overrides,
                'axes': axes, 'verdict': verdict}
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def stored(out: Path) -> list[dict]:
    return ResultStore(out / 'results.parquet').rows()


# --- the sweep file


@pytest.fixture(scope='module')
def sampled_sweep(tmp_path_factory) -> tuple[Path, object]:
    """(file, load_sweep) of a 2 x 2 grid times 5 Latin-hypercube samples of two ranges, repeated twice."""
    path = write_sweep(tmp_path_factory.mktemp('sampled'), [
        {'key': 'controller.gains.K[6]', 'values': [20.0, 24.0]},
        {'key': 'plant.wrench_pulses[0].force_n[2]', 'values': [-5.0, 5.0]},
        {'key': 'controller.gains.rho', 'range': [4.0, 6.0], 'log': True},
        {'key': 'plant.dq_noise_std_rad_s', 'range': [0.0, 0.01]}],
        overrides={**SHORT, 'plant': {'wrench_pulses': [{'start_s': 0.1, 'duration_s': 0.1, 'force_n': [1, 2, 3]}]}},
        sampling='latin_hypercube', samples=5, seed=3, repeats=2)
    return path, load_sweep(path)


def test_runs_are_the_grid_times_samples_times_repeats(sampled_sweep):
    _, sweep = sampled_sweep
    assert len(sweep.runs) == 2 * 2 * 5 * 2
    assert len({run.key for run in sweep.runs}) == len(sweep.runs)
    assert sorted({run.seed for run in sweep.runs}) == [0, 1]


def test_each_run_sets_its_axis_values(sampled_sweep):
    _, sweep = sampled_sweep
    for run in sweep.runs:
        params, sc = run.params, run.scenario
        k = np.asarray(sc.controller_parameters['gains.K'], dtype=float)
        assert k[6] == params['controller.gains.K[6]'] and np.all(k[:6] == 25.0)   # one element, the rest as based
        assert list(sc.plant['wrench_pulses'][0]['force_n']) == [1, 2, params['plant.wrench_pulses[0].force_n[2]']]
        assert sc.controller_parameters['gains.rho'] == params['controller.gains.rho']
        assert sc.plant['dq_noise_std_rad_s'] == params['plant.dq_noise_std_rad_s']
        assert sc.seed == run.seed and sc.duration_s == 0.6


def test_latin_hypercube_puts_one_sample_in_each_stratum_fixed_by_the_seed(sampled_sweep):
    """Each of the 5 strata of each sampled axis holds exactly one sample point; the seed fixes them."""
    path, sweep = sampled_sweep
    rho = sorted({run.params['controller.gains.rho'] for run in sweep.runs})
    noise = sorted({run.params['plant.dq_noise_std_rad_s'] for run in sweep.runs})
    assert len(rho) == len(noise) == 5
    assert sorted(np.floor(5 * np.log(np.array(rho) / 4.0) / np.log(1.5)).astype(int)) == [0, 1, 2, 3, 4]
    assert sorted(np.floor(np.array(noise) / 0.002).astype(int)) == [0, 1, 2, 3, 4]
    assert [r.key for r in load_sweep(path).runs] == [r.key for r in sweep.runs]


def test_a_scalar_sets_every_element_of_an_array_parameter(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, [{'key': 'controller.gains.K', 'values': [22.0]}]))
    assert np.asarray(sweep.runs[0].scenario.controller_parameters['gains.K']).tolist() == [22.0] * 7


PUSHES = [[{'start_s': 0.1, 'duration_s': 0.1, 'force_n': [5.0, 0.0, 0.0]}],
          [{'start_s': 0.1, 'duration_s': 0.1, 'force_n': [0.0, 5.0, 0.0]}]]


def test_accepted_set_runs_each_draw_their_own_gains_on_every_base(tmp_path):
    path = write_sweep(tmp_path, [{'key': 'plant.wrench_pulses', 'values': PUSHES, 'labels': ['x', 'y']}],
                       sampling='accepted_set', samples=3, seed=7, overrides={'scenario': {'duration_s': 0.3}},
                       verdict={'max_pos_violation_rad': 0.0})
    document = yaml.safe_load(path.read_text())
    document['sweep']['base'] = [str(BASE), str(BASE.with_name('task_space.yaml'))]
    path.write_text(yaml.safe_dump(document))
    sweep = load_sweep(path)
    assert len(sweep.runs) == 2 * 2 * 3 and sweep.draws
    assert len({run.key for run in sweep.runs}) == len({run.draw for run in sweep.runs}) == len(sweep.runs)
    assert {run.params['sweep.base'] for run in sweep.runs} == set(document['sweep']['base'])
    assert {a.key: a.labels for a in sweep.axes}['plant.wrench_pulses'] == ('x', 'y')
    for run in sweep.runs[:1] + sweep.runs[-1:]:
        outcome = execute_run(run.scenario, 'sit', run.draw)
        drawn = outcome['drawn']
        assert 'summary' in outcome, outcome.get('error')
        assert drawn == draw_accepted_gains(np.random.default_rng(list(run.draw)),
                                            run.scenario.controller_parameters)   # seeded by the run, anywhere
        ControllerConfig.from_parameters({**run.scenario.controller_parameters, **drawn})


@pytest.mark.parametrize('change, named', [
    ({'sampling': 'accepted_set', 'samples': 2, 'axes': [{'key': 'controller.gains.rho', 'range': [1.0, 2.0]}]},
     "axes[0].range' = [1.0, 2.0]"),
    ({'axes': [{'key': 'plant.wrench_pulses', 'values': PUSHES}]}, 'axes[0].labels'),
    ({'axes': [{'key': 'plant.wrench_pulses', 'values': PUSHES, 'labels': ['x', 'x']}]}, 'axes[0].labels'),
])
def test_a_bad_accepted_set_or_structured_axis_is_refused_naming_it(tmp_path, change, named):
    settings = {k: v for k, v in change.items() if k != 'axes'}
    path = write_sweep(tmp_path, change['axes'], **settings)
    with pytest.raises(ConfigError, match=re.escape(named)):
        load_sweep(path)


@pytest.mark.parametrize('change, named', [
    ({'axes': [{'key': 'controller.gains.rhoo', 'values': [1.0]}]}, "axes[0].key' = 'controller.gains.rhoo'"),
    ({'axes': [{'key': 'controller.gains.rho', 'values': [6.0, 1e9]}]}, 'axes[0].values[1]'),
    ({'axes': [{'key': 'plant.payload_mass_kg', 'values': [0.0, -2.0]}]}, 'axes[0].values[1] (plant.payload_mass_kg'),
    ({'axes': [{'key': 'plant.wrench_pulses[0].force_n[0]', 'values': [1.0]}]}, "axes[0].key' = 'plant.wrench_pulses"),
    ({'axes': [{'key': 'controller.gains.rho', 'range': [1.0, 2.0]}]}, "axes[0].range' = [1.0, 2.0]"),
    ({'axes': [{'key': 'plant.payload_mass_kg', 'values': [0.0, 0.0]}]}, 'axes[0].values'),
    ({'axes': [{'key': 'scenario.seed', 'values': [1, 2]}]}, "axes[0].key' = 'scenario.seed'"),
    ({'verdict': {'settle_by': 'T'}}, "verdict.settle_by' = 'T'"),
    ({'verdict': {'max_err_after_T': -1.0}}, "verdict.max_err_after_T' = -1.0"),
    ({'sweep': {'base': str(BASE), 'sampling': 'sobol'}}, "sweep.sampling' = 'sobol'"),
    ({'sweep': {'base': str(BASE), 'repeat': 2}}, "sweep.repeat' = 2"),
    ({'overrides': {'scenario': {'duration_s': -1.0}}}, 'overrides on'),
])
def test_a_bad_sweep_file_exits_2_with_one_line_naming_the_key(tmp_path, capsys, change, named):
    document = {'sweep': {'base': str(BASE)}, 'overrides': SHORT,
                'axes': [{'key': 'plant.payload_mass_kg', 'values': [0.0]}], 'verdict': VERDICT, **change}
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(document))
    assert main([str(path), '--out', str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and named in err and 'allowed' in err, err
    assert not (tmp_path / 'out').exists()                          # refused before anything ran


def test_the_verdict_passes_only_inside_every_bound_with_the_tightest_ratio_as_margin():
    verdict = Verdict({'settle_by_s': 'T', 'max_err_after_T': 0.01, 'max_pos_violation_rad': 0.0})
    good = {'settle_time_s': 3.0, 'T_s': 4.0, 'max_err_after_T': 0.002, 'max_pos_violation_rad': 0.0}
    assert verdict.judge(good) == (True, pytest.approx(0.25), 'settle_by_s')
    assert verdict.judge({**good, 'max_err_after_T': 0.009}) == (True, pytest.approx(0.1), 'max_err_after_T')
    assert verdict.judge({**good, 'max_pos_violation_rad': 1e-6})[::2] == (False, 'max_pos_violation_rad')
    never = verdict.judge({**good, 'settle_time_s': None})
    assert never[0] is False and never[1] == -math.inf and never[2] == 'settle_by_s'
    recovery = Verdict({'recover_within_s': 'T', 'max_final_err': 'tolerance'})
    pushed = {'T_s': 4.0, 'tolerance': 0.01, 'final_err': 0.002, 'disturbance_end_s': 2.3, 'recovered_within_s': 1.0}
    assert recovery.judge(pushed) == (True, pytest.approx(0.75), 'recover_within_s')
    assert recovery.judge({**pushed, 'recovered_within_s': None})[::2] == (False, 'recover_within_s')   # never
    assert recovery.judge({**pushed, 'recovered_within_s': None, 'disturbance_end_s': None})[0]   # no push


# --- on a real LocalCluster of 2 worker processes


@pytest.fixture(scope='module')
def small_sweep(tmp_path_factory):
    """rho x payload on case a (shortened), on 2 worker processes, with the scaling pass (2 runs)."""
    tmp_path = tmp_path_factory.mktemp('sweep')
    path = write_sweep(tmp_path, [{'key': 'controller.gains.rho', 'values': [4.0, 5.0, 6.0]},
                                  {'key': 'plant.payload_mass_kg', 'values': [0.0, 1.2]}], scaling_runs=2)
    out = tmp_path / 'out'
    assert main([str(path), '--out', str(out), '--workers', '2']) == 0
    return load_sweep(path), out, yaml.safe_load((out / 'summary.json').read_text())


def test_a_sweep_on_two_worker_processes_stores_every_run_once_as_run_in_process(small_sweep):
    sweep, out, summary = small_sweep
    rows = {row['run_key']: row for row in stored(out)}
    assert len(rows) == len(sweep.runs) == summary['runs'] == 6 and summary['failed_runs'] == 0
    assert summary['workers'] == 2 and summary['scaling']['runs'] == 2 and summary['scaling']['identical_results']
    assert summary['scaling_vs_one_worker'] > 0 and summary['runs_per_s'] > 0
    assert all(row['worker'].split(':')[1] != str(os.getpid()) for row in rows.values())   # on the workers
    assert {row['worker_model_builds'] for row in rows.values()} == {1}   # the model compiled once per worker
    for run in sweep.runs:
        row = rows[run.key]
        assert (row['controller.gains.rho'], row['plant.payload_mass_kg']) == tuple(run.params.values())
        recording, _ = run_in_process(run.scenario)                # the same run here gives the same figures
        local = summarize(recording, scenario=run.scenario.name, controller='sit', tolerance=run.scenario.tolerance,
                          wall_time_s=0.0)
        for key in ('settle_time_s', 'max_err_after_T', 'max_torque_ratio', 'ticks'):
            assert row[key] == local[key], key
        assert (row['passed'], row['binding_rule']) == sweep.verdict.judge(local)[::2]
    passed = [row['passed'] for row in rows.values()]
    assert summary['pass_fraction'] == pytest.approx(sum(passed) / len(passed))
    assert 0 < summary['pass_fraction'] < 1                         # 1.2 kg settles late below rho = 6
    assert (out / 'heatmap_controller_gains_rho__plant_payload_mass_kg.png').stat().st_size > 0
    files = [p.name for p in (out / 'results.parquet').iterdir()]
    assert len(files) == 1 and files[0].startswith('table-')            # folded into one table at the end
    assert pq.read_table(out / 'results.parquet').num_rows == 6         # the directory reads as one dataset


def test_the_best_gain_set_is_the_largest_passing_every_run(small_sweep):
    _, out, summary = small_sweep
    rows = stored(out)
    passing = [rho for rho in (4.0, 5.0, 6.0)
               if all(r['passed'] for r in rows if r['controller.gains.rho'] == rho)]
    assert passing and passing != [4.0, 5.0, 6.0]
    assert summary['best_gain_set']['params'] == {'controller.gains.rho': max(passing)}
    document = yaml.safe_load((out / 'best_gains.yaml').read_text())
    parameters = document['sit_controller']['ros__parameters']
    assert parameters['gains']['rho'] == max(passing)
    assert parameters['gains']['K'] == [25.0] * 7 and parameters['tbg']['T_s'] == [0.4]   # the run's, not defaults


def _node_with_params_file(path: Path):
    """A ControllerNode in a fresh context on a test domain, started with --params-file path; the ConfigError
    it raises if it refuses the file."""
    import rclpy
    from rclpy.context import Context

    from sit_controller.ros.controller_node import ControllerNode

    from ros_helpers import next_domain_id
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    try:
        node = ControllerNode(context=context, cli_args=['--ros-args', '--params-file', str(path)])
        rho = node.get_parameter('gains.rho').value
        node.destroy_node()
        return rho
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.ros
def test_the_node_starts_with_the_best_gain_file(small_sweep):
    _, out, _ = small_sweep
    best = yaml.safe_load((out / 'best_gains.yaml').read_text())
    assert _node_with_params_file(out / 'best_gains.yaml') == best['sit_controller']['ros__parameters']['gains']['rho']


@pytest.mark.ros
def test_the_node_refuses_the_best_gain_file_with_rho_out_of_range(small_sweep, tmp_path):
    _, out, _ = small_sweep
    bad = yaml.safe_load((out / 'best_gains.yaml').read_text())
    bad['sit_controller']['ros__parameters']['gains']['rho'] = 1e9
    (tmp_path / 'bad.yaml').write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match='gains.rho'):
        _node_with_params_file(tmp_path / 'bad.yaml')


# --- SIGKILL and resume


def _group_alive(pgid: int) -> bool:
    """A live (not zombie) process in process group pgid."""
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != 'Z':
            return True
    return False


def test_a_sweep_rerun_after_sigkill_runs_each_unfinished_run_once(tmp_path, capsys):
    path = write_sweep(tmp_path, [{'key': 'controller.gains.rho', 'values': [4.0, 5.0, 6.0]},
                                  {'key': 'plant.payload_mass_kg', 'values': [0.0, 0.5, 1.0, 1.5]}],
                       overrides={**SHORT, 'scenario': {'duration_s': 2.0, 'initial_offset_deg': 10.0}})
    out = tmp_path / 'out'
    parts = out / 'results.parquet'
    log = (tmp_path / 'killed.log').open('w')
    proc = subprocess.Popen([sys.executable, '-m', 'sit_controller.experiment.sweep_cli', str(path), '--out', str(out),
                             '--workers', '2'], stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list(parts.glob('run-*.parquet'))) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        log.close()
    deadline = time.monotonic() + 20
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _group_alive(proc.pid)                                 # no worker left behind
    before = {row['run_key']: row for row in stored(out)}
    assert 3 <= len(before) < 12, (tmp_path / 'killed.log').read_text()   # killed mid-way
    assert not (out / 'summary.json').exists()
    (parts / 'run-torn.parquet.tmp').write_bytes(b'PAR1 cut short')   # a write the kill interrupted

    capsys.readouterr()
    assert main([str(path), '--out', str(out), '--workers', '1']) == 0
    assert f'{len(before)} already in' in capsys.readouterr().err
    summary = yaml.safe_load((out / 'summary.json').read_text())
    after = stored(out)
    assert sorted(row['run_key'] for row in after) == sorted(run.key for run in load_sweep(path).runs)   # each once
    assert summary['finished_before'] == len(before) and summary['ran_now'] == 12 - len(before)
    for row in after:                     # the runs finished before the kill are the stored ones, not re-run
        if row['run_key'] in before:
            assert (row['worker'], row['wall_time_s']) == (before[row['run_key']]['worker'],
                                                           before[row['run_key']]['wall_time_s'])
    assert not list(parts.glob('*.tmp'))


def test_a_sweep_runs_on_an_existing_dask_cluster(tmp_path):
    """`dask scheduler` and `dask worker` as the README starts them on other machines, here on localhost."""
    bin_dir = Path(sys.executable).parent
    scheduler_file = tmp_path / 'scheduler.json'
    logs = [(tmp_path / f'{name}.log').open('w') for name in ('scheduler', 'worker')]
    processes = [subprocess.Popen([str(bin_dir / 'dask'), 'scheduler', '--scheduler-file', str(scheduler_file),
                                   '--host', '127.0.0.1', '--port', '0', '--no-dashboard'],
                                  stdout=logs[0], stderr=subprocess.STDOUT, start_new_session=True)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        processes.append(subprocess.Popen([str(bin_dir / 'dask'), 'worker', '--scheduler-file', str(scheduler_file),
                                           '--nworkers', '2', '--nthreads', '1', '--no-dashboard'],
                                          stdout=logs[1], stderr=subprocess.STDOUT, start_new_session=True))
        address = yaml.safe_load(scheduler_file.read_text())['address']
        path = write_sweep(tmp_path, [{'key': 'plant.payload_mass_kg', 'values': [0.0, 1.0, 2.0]}])
        out = tmp_path / 'out'
        assert main([str(path), '--out', str(out), '--scheduler', address, '--workers', '2', '--no-plots']) == 0
        summary = yaml.safe_load((out / 'summary.json').read_text())
        assert summary['workers'] == 2 and summary['runs'] == 3 and summary['failed_runs'] == 0
        workers = {row['worker'] for row in stored(out)}
        assert all(pid.split(':')[1] != str(os.getpid()) for pid in workers)
    finally:
        for process in processes:
            os.killpg(process.pid, signal.SIGTERM)
        for process in processes:
            try:
                process.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(5)
        for log in logs:
            log.close()


def test_the_shipped_gain_sweep_sweeps_two_gains_then_a_plant_field():
    gains = load_sweep(ROOT / 'config' / 'sweeps' / 'case_a_gains.yaml')
    assert [a.is_gain for a in gains.axes] == [True, True, False]


def test_the_shipped_robustness_map_has_at_least_100_short_runs():
    robustness = load_sweep(ROOT / 'config' / 'sweeps' / 'case_a_robustness.yaml')
    assert len(robustness.runs) >= 100 and {a.key for a in robustness.axes} == {
        'plant.payload_mass_kg', 'plant.wrench_pulses[0].force_n[0]', 'plant.dq_noise_std_rad_s'}
    assert all(run.scenario.duration_s <= 5.0 for run in robustness.runs)


def test_the_store_reads_each_run_once_whatever_a_kill_left_mid_compaction(tmp_path):
    store = ResultStore(tmp_path / 'results.parquet')
    store.append({'run_key': 'a', 'x': 1.0, 'settle_time_s': None, 'error': None})
    store.append({'run_key': 'b', 'x': 2.0, 'settle_time_s': 3.5, 'error': 'ValueError: non-finite torque'})
    rows = store.rows()
    table = store.compact([{**row, 'passed': row['run_key'] == 'b'} for row in rows])
    store.append({'run_key': 'a', 'x': 1.0, 'settle_time_s': None, 'error': None})   # as if its removal was cut short
    assert store.finished() == {'a', 'b'}
    by_key = {row['run_key']: row for row in store.rows()}
    assert len(store.rows()) == 2 and by_key['b']['passed'] is True and by_key['b']['settle_time_s'] == 3.5
    assert by_key['b']['error'].startswith('ValueError') and by_key['a']['settle_time_s'] is None
    store.compact(store.rows())
    assert not table.exists() and len(list(store.path.iterdir())) == 1 and len(store.rows()) == 2
