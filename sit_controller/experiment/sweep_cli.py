"""sit-sweep SWEEP.yaml --out DIR [--workers N] [--scheduler ADDRESS]: a sweep of in-process runs on Dask.

Runs go to an embedded LocalCluster of worker processes (one per core, or --workers N), or to an
existing cluster (--scheduler tcp://host:8786). Each worker loads the compiled kernels and the MuJoCo
model once (WarmUpPlugin), not per run. Every finished run is appended to DIR/results.parquet as it
arrives (sweep_store), so a re-run skips what is there and a killed sweep loses only the runs in
flight. Before the main pass, `scaling_runs` of the pending runs are timed on one worker, then the same
runs on all workers: scaling_vs_one_worker = t(1 worker) / t(all workers).

Writes DIR/results.parquet (a dataset directory), DIR/summary.json, DIR/heatmap_<a>__<b>.png for
each pair of axes, and DIR/best_gains.yaml (the largest passing gain set, when gains are swept).
Exit 2 on a bad sweep file (one line naming file, key, value and what is allowed).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from distributed import Client, LocalCluster, WorkerPlugin, as_completed
from tqdm import tqdm

from sit_controller.core.accepted_set import draw_accepted_gains
from sit_controller.core.param_spec import ConfigError
from sit_controller.experiment.compare import provenance
from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import build_plant, cached_model, run_in_process
from sit_controller.experiment.scenario import Scenario
from sit_controller.experiment.sweep import Run, Sweep, load_sweep
from sit_controller.experiment.sweep_report import best_gain_set, plot_heatmaps, write_parameter_file
from sit_controller.experiment.sweep_store import KEY_COLUMN, ResultStore


class WarmUpPlugin(WorkerPlugin):
    """On each worker, once: the core's compiled kernels loaded and the base scenario's plant model
    compiled (runner.cached_model keeps it for every run of that process)."""

    name = 'sit-sweep-warm-up'

    def __init__(self, base: Scenario):
        self.base = base

    def setup(self, worker=None):
        """Load the compiled kernels and build the base plant once in this worker."""
        from sit_controller.core.warmup import warm_up
        warm_up()
        build_plant(self.base)


def execute_run(scenario: Scenario, controller: str, draw: tuple[int, int] | None = None) -> dict:
    """One run on a worker: its summary, or the exception it raised (a crashed run is a result too); with `draw`
    (seed, index) its gains drawn first from the accepted set (core.accepted_set), returned as `drawn`."""
    drawn = None
    try:
        if draw is not None:
            drawn = draw_accepted_gains(np.random.default_rng(list(draw)), scenario.controller_parameters)
            scenario = dataclasses.replace(scenario, controller_parameters={**scenario.controller_parameters,
                                                                           **drawn})
        recording, wall_time_s = run_in_process(scenario, controller)
        outcome = {'summary': summarize(recording, scenario=scenario.name, controller=controller,
                                        tolerance=scenario.tolerance, wall_time_s=wall_time_s)}
    except Exception as err:   # noqa: BLE001  (the run's failure is recorded, the sweep goes on)
        outcome = {'error': f'{type(err).__name__}: {err}'}
    # where it ran, and how often that process has compiled a plant model so far (1: once per worker)
    if drawn is not None:
        outcome['drawn'] = drawn
    return {**outcome, 'worker': f'{socket.gethostname()}:{os.getpid()}',
            'worker_model_builds': cached_model.cache_info().misses}


def result_row(sweep: Sweep, run: Run, outcome: dict) -> dict:
    """The stored row: key, axis values, seed, verdict (passed, margin, binding rule), summary keys."""
    row = {KEY_COLUMN: run.key, 'controller': sweep.controller, **run.params, 'seed': run.seed,
           'error': outcome.get('error'), 'worker': outcome.get('worker'),
           'worker_model_builds': outcome.get('worker_model_builds')}
    if 'drawn' in outcome:
        row['drawn'] = outcome['drawn']
    if 'summary' in outcome:
        passed, margin, rule = sweep.verdict.judge(outcome['summary'])
        row.update(passed=passed, margin=margin, binding_rule=rule, **outcome['summary'])
    else:
        row.update(passed=False, margin=math.nan, binding_rule='crashed')
    return row


def open_client(workers: int | None, scheduler: str | None, base: Scenario) -> tuple[Client, LocalCluster | None]:
    """A client of the given scheduler (waiting for `workers` workers if given), or of an embedded
    LocalCluster of `workers` single-threaded worker processes (default: one per core)."""
    if scheduler:
        client = Client(scheduler, timeout='30s')
        if workers:
            client.wait_for_workers(workers, timeout=120)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=workers or len(os.sched_getaffinity(0)), threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    client.register_plugin(WarmUpPlugin(base))
    return client, cluster


def worker_slots(client: Client) -> list[str]:
    """One entry per worker thread (what runs at once), by worker address."""
    info = client.scheduler_info(n_workers=-1)['workers']
    return [address for address, worker in sorted(info.items()) for _ in range(worker.get('nthreads', 1))]


def run_batch(client: Client, sweep: Sweep, runs: Sequence[Run], tag: str, on_result, workers=None,
              bar: tqdm | None = None) -> tuple[float, int]:
    """Submit runs (optionally restricted to `workers`), call on_result(run, outcome) as each one
    finishes; returns (wall time s, runs lost to a dead worker)."""
    started = time.perf_counter()
    futures = {client.submit(execute_run, run.scenario, sweep.controller, run.draw, key=f'sit-run-{tag}-{run.key}',
                             workers=workers, allow_other_workers=False, retries=0): run for run in runs}
    lost = 0
    for future in as_completed(futures):
        run = futures[future]
        if future.status == 'finished':
            on_result(run, future.result())
        else:
            lost += 1
            reason = repr(future.exception()) if future.status == 'error' else future.status   # a dead worker
            tqdm.write(f'sit-sweep: run {run.params} seed {run.seed} lost: {reason}', file=sys.stderr)
        if bar is not None:
            bar.update(1)
        future.release()
    return time.perf_counter() - started, lost


def measure_scaling(client: Client, sweep: Sweep, pending: list[Run], count: int, store_result) -> dict | None:
    """Time `count` pending runs (spread over the plan) on one worker, then the same runs on all;
    the first pass's results are stored, the second's only compared with them."""
    slots = worker_slots(client)
    if count <= 0 or len(pending) < count or len(slots) < 2:
        return None
    subset = [pending[round(i * (len(pending) - 1) / max(count - 1, 1))] for i in range(count)]
    first: dict[str, dict] = {}

    def keep(run, outcome):
        first[run.key] = outcome
        store_result(run, outcome)
    with tqdm(total=count, desc='scaling: 1 worker', unit='run', disable=None, file=sys.stderr) as bar:
        one_s, _ = run_batch(client, sweep, subset, 'one', keep, workers=[slots[0]], bar=bar)
    same = []
    with tqdm(total=count, desc=f'scaling: {len(slots)} workers', unit='run', disable=None, file=sys.stderr) as bar:
        all_s, _ = run_batch(client, sweep, subset, 'all', lambda run, outcome: same.append(
            _same_result(first.get(run.key), outcome)), bar=bar)
    return {'runs': count, 'one_worker_s': one_s, 'all_workers_s': all_s, 'workers': len(slots),
            'scaling_vs_one_worker': one_s / all_s, 'identical_results': all(same)}


def _same_result(a: dict | None, b: dict) -> bool:
    """Two executions of one run agree (deterministic plant and law) up to their wall times."""
    if a is None or ('summary' in a) != ('summary' in b):
        return False
    if 'summary' not in a:
        return a['error'] == b['error']
    def facts(summary):
        return json.dumps({k: v for k, v in summary.items() if k != 'wall_time_s'}, sort_keys=True)
    return facts(a['summary']) == facts(b['summary'])


def write_outputs(sweep: Sweep, store: ResultStore, out: Path, facts: dict, plots: bool) -> dict:
    """Re-judge every stored run of the plan with the sweep's verdict, compact the table, write
    summary.json, heatmaps and best_gains.yaml; returns the summary."""
    rows = {row[KEY_COLUMN]: row for row in store.rows()}
    plan = {run.key for run in sweep.runs}
    for row in rows.values():
        if row[KEY_COLUMN] in plan and not row.get('error'):
            row['passed'], row['margin'], row['binding_rule'] = sweep.verdict.judge(row)
    store.compact(rows.values())
    results = {key: row for key, row in rows.items() if key in plan}
    crashed = [row for row in results.values() if row.get('error')]
    passed = sum(bool(row.get('passed')) for row in results.values())
    best = best_gain_set(sweep.axes, sweep.runs, results)
    summary = {
        'sweep': sweep.name, 'source': sweep.source, 'controller': sweep.controller,
        'runs': len(results), 'planned_runs': len(sweep.runs),
        'failed_runs': len(crashed) + facts['lost_runs'],
        'pass_fraction': passed / len(results) if results else None,
        'passed_runs': passed,
        **facts,
        'verdict': sweep.verdict.bounds,
        'axes': [{'key': a.key, 'label': a.label, **({'values': list(a.values)} if a.values is not None
                                                       else {'range': list(a.range), 'log': a.log})}
                 for a in sweep.axes],
        'failed': [{**{a.key: row.get(a.key) for a in sweep.axes}, 'seed': row.get('seed'), 'error': row['error']}
                   for row in crashed[:20]],
        'binding_rules': _counts(row.get('binding_rule') for row in results.values() if not row.get('passed')),
    }
    if 'run' in best:
        note = (f'sit-sweep {sweep.source}: the largest gain set passing every run it was tried in\n'
                f'{best["params"]} (smallest margin {best["min_margin"]:.3f})')
        path = write_parameter_file(best['run'], out / 'best_gains.yaml', note)
        summary['best_gain_set'] = {'file': path.name, 'params': best['params'], 'min_margin': best['min_margin']}
    else:
        summary['best_gain_set'] = {'file': None, 'reason': best['reason']}
    if plots:
        figures = plot_heatmaps(sweep.axes, sweep.runs, results, out, f'{sweep.name}: {passed}/{len(results)} pass',
                                sweep.heatmap_bins)
        summary['heatmaps'] = [p.name for p in figures]
    summary = json.loads(json.dumps(summary, default=str), parse_constant=lambda _: None)   # inf, NaN -> null
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    return summary


def _counts(values) -> dict:
    counts: dict = {}
    for value in values:
        counts[value] = counts.get(value, 0) + 1
    return counts


def main(argv: list[str] | None = None) -> int:
    """`sit-sweep SWEEP.yaml --out DIR`: run (or resume) the sweep on Dask and write its report."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog='sit-sweep', description=__doc__.splitlines()[0])
    parser.add_argument('sweep', type=Path, help='sweep YAML (config/sweeps/*.yaml)')
    parser.add_argument('--out', type=Path, required=True, help='output directory (reuse it to resume)')
    parser.add_argument('--workers', type=int, default=None,
                        help='worker processes of the embedded cluster (default: one per core); with '
                             '--scheduler, wait for this many workers')
    parser.add_argument('--scheduler', default=None, help='address of a running Dask scheduler, tcp://host:8786')
    parser.add_argument('--scaling-runs', type=int, default=None,
                        help='runs timed on 1 worker then on all (default: the sweep file, 8); 0: skip')
    parser.add_argument('--no-plots', action='store_true', help='no heatmaps')
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error('--workers must be at least 1')
    started = time.perf_counter()
    try:
        sweep = load_sweep(args.sweep)
    except ConfigError as err:
        print(f'sit-sweep: {err}', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    store = ResultStore(args.out / 'results.parquet')
    finished = store.finished()
    pending = [run for run in sweep.runs if run.key not in finished]
    print(f'sit-sweep: {len(sweep.runs)} runs, {len(sweep.runs) - len(pending)} already in '
          f'{store.path}, {len(pending)} to run', file=sys.stderr)

    def store_result(run, outcome):
        store.append(result_row(sweep, run, outcome))

    client, cluster = open_client(args.workers, args.scheduler, sweep.base)
    try:
        slots = worker_slots(client)
        count = sweep.scaling_runs if args.scaling_runs is None else args.scaling_runs
        scaling = measure_scaling(client, sweep, pending, count, store_result)
        done = store.finished()
        rest = [run for run in pending if run.key not in done]
        with tqdm(total=len(rest), desc=sweep.name, unit='run', disable=None, file=sys.stderr) as bar:
            main_s, lost = run_batch(client, sweep, rest, 'main', store_result, bar=bar)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    facts = {'workers': len(slots), 'ran_now': len(pending) - lost, 'finished_before': len(sweep.runs) - len(pending),
             'lost_runs': lost, 'runs_per_s': (len(rest) - lost) / main_s if rest else None,
             'scaling_vs_one_worker': scaling['scaling_vs_one_worker'] if scaling else None, 'scaling': scaling,
             'wall_time_s': None, 'load_average': list(os.getloadavg()),
             'provenance': provenance(argv, prog='sit-sweep')}
    facts['wall_time_s'] = time.perf_counter() - started
    summary = write_outputs(sweep, store, args.out, facts, plots=not args.no_plots)
    shown = ('runs', 'failed_runs', 'pass_fraction', 'workers', 'runs_per_s', 'scaling_vs_one_worker', 'wall_time_s')
    print(json.dumps({k: summary[k] for k in shown}, indent=2))
    print(f'wrote {args.out / "summary.json"}, {store.path}' +
          (f', {summary["best_gain_set"]["file"]}' if summary['best_gain_set']['file'] else '') +
          ''.join(f', {name}' for name in summary.get('heatmaps', [])))
    return 0


if __name__ == '__main__':
    sys.exit(main())
