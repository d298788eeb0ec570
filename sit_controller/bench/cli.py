"""sit-bench --out FILE.json [--quick]: the measured figures of the 1 kHz loop (docs/realtime.md).

Sections, all in one run on this machine (medians and percentiles, with the spread of the
per-round percentile over 5 equal rounds where the figure is a latency):

    law_*          SitController.step on a closed-loop in-process run (plant not timed, gc off):
                   joint space (config/experiments/joint_space.yaml) and the 7-D task-space stack
                   with Pinocchio (config/experiments/task_space.yaml)
    rt_*, node_path_*, controller_cpu_fraction, bridge_cpu_fraction
                   the controller node (executor: fast) against the bridge in `realtime` mode,
                   two processes, wall clock, for --duration-s (60 s): the bridge measures
                   state publish -> first command after it (latency), command rate and period,
                   deadline misses (ticks no new command followed before the next tick); the
                   node measures state taken -> command published (node path); CPU from /proc
    stock_*        the same node with `executor: stock` (rclpy SingleThreadedExecutor callbacks),
                   same bridge, same duration, in the same run; speedup_latency_vs_stock =
                   stock_rt_latency_us_p50 / rt_latency_us_p50
    lockstep_rtf   sit-experiment --transport ros of joint_space.yaml (lockstep, two processes):
                   simulated time / wall time of the stepping loop, as the bridge measures it
                   (lockstep_rtf_end_to_end: the summary's real_time_factor, with process start-up)
    logging_*      ControllerLog per-tick cost (state + command + telemetry, enqueue only)

Benchmarks report; tests do not time (test_bench.py only checks that every key is a number).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import shlex
import sys
import tempfile
import time
from pathlib import Path

import yaml

from sit_controller.paths import config_dir
from sit_controller.ros import processes
from sit_controller.ros.threads import ROBOT_PC_FIFO_PRIORITY, realtime_launch_prefix

CONFIG = config_dir()
KEYS = ('law_joint_us_p50', 'law_joint_us_p99', 'law_task_us_p50', 'law_task_us_p99', 'node_path_us_p50',
        'node_path_us_p99', 'rt_rate_hz', 'rt_period_us_p99', 'rt_deadline_miss_fraction', 'rt_latency_us_p50',
        'rt_latency_us_p99', 'controller_cpu_fraction', 'lockstep_rtf', 'stock_rt_rate_hz',
        'stock_rt_latency_us_p50', 'speedup_latency_vs_stock')


def _cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s), from /proc/<pid>/stat."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def law_figures(ticks: int) -> dict:
    from sit_controller.bench.law_bench import time_law_steps
    joint = time_law_steps(CONFIG / 'experiments' / 'joint_space.yaml', ticks)
    task = time_law_steps(CONFIG / 'experiments' / 'task_space.yaml', ticks)
    return {'law_joint_us_p50': joint['p50'], 'law_joint_us_p99': joint['p99'],
            'law_task_us_p50': task['p50'], 'law_task_us_p99': task['p99'],
            'law_joint_us': joint, 'law_task_us': task}


def realtime_loop(executor: str, duration_s: float, warmup_s: float, work_dir: Path, domain_id: int,
                  launch_prefix: tuple[str, ...] = ()) -> dict:
    """The controller (executor fast|stock) against the realtime bridge; the two nodes' statistics."""
    work_dir.mkdir(parents=True, exist_ok=True)
    bridge_results, node_results = work_dir / 'bridge_results.json', work_dir / 'controller_results.json'
    bridge_params = work_dir / 'bridge_params.yaml'
    bridge_params.write_text(yaml.safe_dump({'sim_bridge': {'ros__parameters': {
        'mode': 'realtime', 'duration_s': float(duration_s + warmup_s), 'results_path': str(bridge_results),
        'comms_loss_ticks': 100000}}}))
    env = processes.ros_environment(domain_id)
    controller_argv = processes.node_argv(
        'sit_controller.ros.controller_node',
        ['--params-file', str(CONFIG / 'controller_joint_space.yaml'), '-p', f'executor:={executor}',
         '-p', f'results_path:={node_results}', '-p', 'state_timeout_s:=1.0'], launch_prefix)
    controller = processes.NodeProcess('controller', controller_argv, env, work_dir / 'controller.log')
    bridge = None
    try:
        time.sleep(1.5)                           # the controller's subscription exists before the first state
        bridge = processes.NodeProcess(
            'bridge', processes.node_argv('sim_bridge.bridge_node', ['--params-file', str(bridge_params)], launch_prefix),
            env, work_dir / 'bridge.log')
        time.sleep(1.0 + warmup_s)                # discovery, first command, the bridge's statistics warm-up
        cpu0 = {p.name: _cpu_seconds(p.pid) for p in (controller, bridge)}
        wall0 = time.monotonic()
        deadline = wall0 + duration_s + 60.0
        while not bridge_results.exists():
            for p in (controller, bridge):
                if not p.alive():
                    raise RuntimeError(f'{p.name} exited with {p.returncode}:\n{p.tail()}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'the bridge wrote no results in {duration_s + 60:.0f} s:\n{bridge.tail()}')
            time.sleep(0.1)
        wall = time.monotonic() - wall0
        cpu = {p.name: (_cpu_seconds(p.pid) - cpu0[p.name]) / wall for p in (controller, bridge)}
    finally:
        codes = {p.name: p.stop() for p in (bridge, controller) if p is not None}
    bridge_stats = json.loads(bridge_results.read_text())
    node_stats = json.loads(node_results.read_text()) if node_results.exists() else {}
    return {'bridge': bridge_stats, 'controller': node_stats, 'cpu_fraction': cpu, 'exit_codes': codes}


def lockstep_figures(duration_s: float, work_dir: Path, domain_id: int) -> dict:
    from sit_controller.experiment.ros_transport import PLANT_DT_S, run_over_ros
    from sit_controller.experiment.scenario import load_scenario
    scenario = load_scenario(CONFIG / 'experiments' / 'joint_space.yaml')
    if duration_s < scenario.duration_s:
        scenario = dataclasses.replace(scenario, duration_s=duration_s)
    results = Path(work_dir) / 'bridge_results.json'
    _, wall_s, extras = run_over_ros(scenario, work_dir, domain_id=domain_id, bridge_results=results)
    loop = json.loads(results.read_text())
    # the loop's real-time factor: simulated ms per wall ms between the bridge's statistics window
    # (from accepted command STATS_WARMUP_COMMANDS on) and the last command; end to end adds process start-up
    loop_rtf = loop['commands'] * PLANT_DT_S / loop['window_s'] if loop['window_s'] > 0 else math.nan
    return {'lockstep_rtf': loop_rtf, 'lockstep_rtf_end_to_end': extras['real_time_factor'],
            'lockstep_sim_s': scenario.duration_s, 'lockstep_wall_s': wall_s,
            'lockstep_misses': extras['lockstep_misses'], 'lockstep_latency_us': loop['latency_us']}


def _value(d: dict | None, *path, default=math.nan):
    for key in path:
        if not isinstance(d, dict) or d.get(key) is None:
            return default
        d = d[key]
    return d


def run(quick: bool, duration_s: float | None, out: Path, fifo_priority: int = ROBOT_PC_FIFO_PRIORITY) -> dict:
    duration_s = duration_s if duration_s is not None else (3.0 if quick else 60.0)
    warmup_s = 1.0 if quick else 3.0
    domain_id = processes.domain_id('bench')
    started = time.time()
    result: dict = {'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
                    'command': ' '.join(shlex.quote(a) for a in ['sit-bench', *sys.argv[1:]]),
                    'machine': {'host': platform.node(), 'cpus': os.cpu_count(), 'kernel': platform.release(),
                                'python': platform.python_version(), 'processor': platform.processor() or
                                platform.machine(), 'load_average_at_start': os.getloadavg()},
                    'quick': quick, 'rt_duration_s': duration_s}
    prefix, scheduler = realtime_launch_prefix(fifo_priority)
    result['scheduler'] = scheduler             # of both nodes, in every run below
    result.update(law_figures(1000 if quick else 5000))
    with tempfile.TemporaryDirectory(prefix='sit-bench-') as tmp:
        tmp = Path(tmp)
        runs = {}
        for executor in ('fast', 'stock'):
            runs[executor] = realtime_loop(executor, duration_s, warmup_s, tmp / executor, domain_id, tuple(prefix))
        result.update(lockstep_figures(2.0 if quick else 8.0, tmp / 'lockstep', domain_id))
    fast, stock = runs['fast'], runs['stock']
    result.update({
        'node_path_us_p50': _value(fast, 'controller', 'node_path_us', 'p50'),
        'node_path_us_p99': _value(fast, 'controller', 'node_path_us', 'p99'),
        'rt_rate_hz': _value(fast, 'bridge', 'command_rate_hz'),
        'rt_period_us_p99': _value(fast, 'bridge', 'command_period_us', 'p99'),
        'rt_deadline_miss_fraction': _value(fast, 'bridge', 'deadline_miss_fraction'),
        'rt_latency_us_p50': _value(fast, 'bridge', 'latency_us', 'p50'),
        'rt_latency_us_p99': _value(fast, 'bridge', 'latency_us', 'p99'),
        'controller_cpu_fraction': fast['cpu_fraction']['controller'],
        'bridge_cpu_fraction': fast['cpu_fraction']['bridge'],
        'stock_rt_rate_hz': _value(stock, 'bridge', 'command_rate_hz'),
        'stock_rt_latency_us_p50': _value(stock, 'bridge', 'latency_us', 'p50'),
        'stock_rt_latency_us_p99': _value(stock, 'bridge', 'latency_us', 'p99'),
        'stock_rt_deadline_miss_fraction': _value(stock, 'bridge', 'deadline_miss_fraction'),
        'stock_node_path_us_p50': _value(stock, 'controller', 'node_path_us', 'p50'),
        'stock_controller_cpu_fraction': stock['cpu_fraction']['controller'],
    })
    result['speedup_latency_vs_stock'] = result['stock_rt_latency_us_p50'] / result['rt_latency_us_p50']
    from sit_controller.bag.overhead import measure_logging_overhead
    logging = measure_logging_overhead(500 if quick else 5000)
    result.update({'logging_us_per_tick_p50': logging['median_us'], 'logging_us_per_tick_p99': logging['p99_us'],
                   'logging_dropped': logging['dropped']})
    result['details'] = {'realtime_fast': fast, 'realtime_stock': stock, 'logging': logging}
    result['wall_time_s'] = time.time() - started
    result['machine']['load_average_at_end'] = os.getloadavg()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=float))
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='sit-bench', description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', type=Path, required=True, help='result JSON file')
    parser.add_argument('--quick', action='store_true', help='short durations (smoke test; figures not meaningful)')
    parser.add_argument('--duration-s', type=float, default=None, help='realtime loop duration per executor (60)')
    parser.add_argument('--fifo-priority', type=int, default=ROBOT_PC_FIFO_PRIORITY,
                        help='start both nodes under chrt -f PRIORITY where permitted (0: SCHED_OTHER); '
                             f'default {ROBOT_PC_FIFO_PRIORITY}')
    args = parser.parse_args(argv)
    result = run(args.quick, args.duration_s, args.out, args.fifo_priority)
    print(f"scheduler: {result['scheduler']}")
    width = max(len(k) for k in KEYS)
    for key in KEYS:
        print(f'{key:{width}s}  {result[key]:.6g}')
    print(f'written: {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
