"""sit-bench --out FILE.json [--quick]: the measured figures of the 1 kHz loop (docs/realtime.md).

Sections, all in one run on this machine (medians and percentiles, with the spread of the
per-round percentile over 5 equal rounds where the figure is a latency). Every 1 kHz run ticks
--duration-s (60) + a warm-up of counted ticks; its statistics start at accepted command 500
(sim_bridge.loop_stats), never after a wall-clock delay:

    law_*          SitController.step on a closed-loop in-process run (plant not timed, gc off):
                   joint space (config/experiments/joint_space.yaml) and the 7-D task-space stack
                   with Pinocchio (config/experiments/task_space.yaml)
    floor_*        the middleware floor (bench/floor.py): a bare two-process ping-pong of the same
                   messages (JointState of 7 joints out, Float64MultiArray of 7 back), QoS, transport,
                   scheduler and wait-set loops, no work on the path; measured by the bridge's code
    rt_*, node_path_*, controller_cpu_fraction, bridge_cpu_fraction
                   the controller node (executor: fast) against the bridge in `realtime` mode, two
                   processes: the bridge measures state publish -> first command after it (latency),
                   command rate and period, deadline misses (ticks no new command followed before
                   the next tick); the node measures state taken -> command published (node path)
                   and state taken -> tick done, telemetry published after the command included
                   (node tick); CPU time from /proc over the bridge's statistics window
    rt_latency_over_floor_p50/_p99   rt_latency_us_pNN / floor_latency_us_pNN
    floor_answer_us_*, node_path_over_floor_answer_*
                   the floor's answering end's state taken -> reply published, and the node path over it:
                   what our work adds to the answering end, without the middleware's two transits
    awake_floor_*, awake_rt_*, awake_node_path_*, awake_rt_latency_over_floor_*
                   the floor and the same pair, each beside one busy process per core pinned to it
                   at SCHED_IDLE (bench.pair.Condition.AWAKE): it never takes time from the pair but
                   keeps every core from idling, as a robot PC set up for real time does; in 8 rounds
                   of a floor run and a pair run (in alternating order), each ratio a median of the
                   rounds' (bench.paired)
    loaded_floor_*, loaded_rt_*, loaded_rt_latency_over_floor_*
                   the same, each beside one CPU-bound SCHED_OTHER process per core (a camera, a
                   planner on the robot PC)
    stock_*        the same node with `executor: stock` (rclpy SingleThreadedExecutor callbacks),
                   same bridge, same duration, in the same run; speedup_latency_vs_stock =
                   stock_rt_latency_us_p50 / rt_latency_us_p50
    spin_*         the floor and the fast pair again with both loops polling for the state from
                   SPIN_BEFORE_STATE_US before it is due (spin_before_state_us; rt.PeriodicTake)
                   instead of sleeping in rcl_wait for it: spin_rt_latency_over_floor_pNN compares
                   like with like; spin_controller_cpu_fraction is what the poll costs
    lockstep_rtf   sit-experiment --transport ros of joint_space.yaml (lockstep, two processes):
                   simulated time / wall time of the stepping loop, as the bridge measures it
                   (lockstep_rtf_end_to_end: the summary's real_time_factor, with process start-up)
    relay_rt_*, relay_cpu_fraction
                   the fast pair again with sit-foxglove (ros.foxglove_relay, default caps) beside it at
                   normal priority and a client subscribed to all its channels (bench.relay_client): its
                   cost on the loop, beside rt_* of the same run; relay_client_messages: what the client got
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
import socket
import sys
import tempfile
import time
from pathlib import Path

import yaml

from sit_controller import cell, processes
from sit_controller.bench import paired
from sit_controller.bench.paired import paired_runs
from sit_controller.paths import config_dir
from sit_controller.ros.loop.threads import ROBOT_PC_FIFO_PRIORITY, realtime_launch_prefix
from sit_controller.stats import figure_at

CONFIG = config_dir()
KEYS = ('law_joint_us_p50', 'law_joint_us_p99', 'law_task_us_p50', 'law_task_us_p99', 'node_path_us_p50',
        'node_path_us_p99', 'rt_rate_hz', 'rt_period_us_p99', 'rt_deadline_miss_fraction', 'rt_latency_us_p50',
        'rt_latency_us_p99', 'controller_cpu_fraction', 'lockstep_rtf', 'stock_rt_rate_hz',
        'stock_rt_latency_us_p50', 'speedup_latency_vs_stock', 'floor_latency_us_p50', 'floor_latency_us_p99',
        'rt_latency_over_floor_p50', 'rt_latency_over_floor_p99', 'loaded_rt_rate_hz',
        'loaded_rt_deadline_miss_fraction', 'loaded_rt_latency_us_p99', 'spin_floor_latency_us_p50',
        'spin_rt_latency_us_p50', 'spin_rt_latency_us_p99', 'spin_rt_deadline_miss_fraction',
        'spin_rt_latency_over_floor_p50', 'spin_rt_latency_over_floor_p99', 'spin_controller_cpu_fraction',
        'relay_rt_deadline_miss_fraction', 'relay_rt_latency_us_p99',
        'awake_floor_latency_us_p50', 'awake_floor_latency_us_p99', 'awake_floor_deadline_miss_fraction',
        'awake_rt_latency_us_p50', 'awake_rt_latency_us_p99', 'awake_rt_deadline_miss_fraction',
        'awake_rt_latency_over_floor_p50', 'awake_rt_latency_over_floor_p99', 'awake_node_path_us_p50',
        'awake_node_path_us_p99', 'loaded_floor_latency_us_p50', 'loaded_floor_latency_us_p99',
        'loaded_floor_deadline_miss_fraction', 'loaded_rt_latency_over_floor_p50', 'loaded_rt_latency_over_floor_p99',
        'node_tick_us_p50', 'awake_node_tick_us_p50', 'floor_answer_us_p50', 'node_path_over_floor_answer_p50',
        'awake_floor_answer_us_p50', 'awake_node_path_over_floor_answer_p50', 'awake_node_path_over_floor_answer_p99',
        'loaded_node_path_over_floor_answer_p50')
SPIN_BEFORE_STATE_US = 200.0      # the spin runs: both loops poll from 200 us before the state is due
PAIRED_CONDITIONS = ('awake', 'loaded')    # measured in paired rounds of the floor and the pair (bench.paired)


def law_figures(ticks: int) -> dict:
    """The p50 / p99 time (us) of one control-law step over `ticks` ticks, for the joint and the task scenario."""
    from sit_controller.bench.law_bench import time_law_steps
    joint = time_law_steps(CONFIG / 'experiments' / 'joint_space.yaml', ticks)
    task = time_law_steps(CONFIG / 'experiments' / 'task_space.yaml', ticks)
    return {'law_joint_us_p50': joint['p50'], 'law_joint_us_p99': joint['p99'],
            'law_task_us_p50': task['p50'], 'law_task_us_p99': task['p99'],
            'law_joint_us': joint, 'law_task_us': task}


def realtime_loop(executor: str, duration_s: float, work_dir: Path, domain_id: int,
                  launch_prefix: tuple[str, ...] = (), condition: str = 'idle', label: str = '',
                  spin_before_state_us: float = 0.0, beside: tuple[str, list[str]] | None = None) -> dict:
    """The controller (executor fast|stock, its spin_before_state_us) against the realtime bridge for
    duration_s of ticks in `condition` (bench.pair.Condition), beside the `beside` process if given;
    the two nodes' statistics (bench.pair.run_pair)."""
    from sit_controller.bench.pair import Condition, run_pair
    work_dir.mkdir(parents=True, exist_ok=True)
    bridge_results, node_results = work_dir / 'bridge_results.json', work_dir / 'controller_results.json'
    bridge_params = work_dir / 'bridge_params.yaml'
    bridge_params.write_text(yaml.safe_dump({'sim_bridge': {'ros__parameters': {
        'mode': 'realtime', 'duration_s': float(duration_s), 'results_path': str(bridge_results),
        'comms_loss_ticks': 100000}}}))
    controller = cell.controller_node((CONFIG / 'controller_joint_space.yaml',), {
        'executor': executor, 'results_path': str(node_results), 'state_timeout_s': 1.0,
        'spin_before_state_us': float(spin_before_state_us)})
    controller_argv = processes.described_node_argv(controller, launch_prefix)
    bridge_argv = processes.described_node_argv(cell.bridge_node((bridge_params,)), launch_prefix)
    return run_pair(label or executor, ('controller', controller_argv), ('bridge', bridge_argv), bridge_results,
                    duration_s, work_dir, processes.ros_environment(domain_id), Condition(condition),
                    answering_results=node_results, beside=beside)


def relay_loop(duration_s: float, work_dir: Path, domain_id: int, launch_prefix: tuple[str, ...]) -> tuple[dict, dict]:
    """The fast pair with sit-foxglove beside it (normal priority, default caps) and a client
    subscribed to every channel it advertises (bench.relay_client, in this process): the pair's
    statistics, and the client's channels and message count."""
    from sit_controller.bench.relay_client import RelayClient
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    relay_argv = [sys.executable, '-m', 'sit_controller.ros.foxglove_relay', '--port', str(port), '--ros-args']
    with RelayClient('127.0.0.1', port) as client:
        figures = realtime_loop('fast', duration_s, work_dir, domain_id, launch_prefix, label='fast + foxglove relay',
                                beside=('relay', relay_argv))
    return figures, {'channels': client.channels, 'messages': client.messages, 'error': client.error}


def lockstep_figures(duration_s: float, work_dir: Path, domain_id: int) -> dict:
    """The lockstep run of the joint scenario over ROS (at most duration_s): its real-time factor and loop
    figures."""
    from sit_controller.experiment.ros_runner import PLANT_DT_S, run_over_ros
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


def _floor_figures(prefix: str, run: str) -> dict:
    """The floor ping's latency p50 / p99, rate and deadline misses of `run`, keyed `<prefix>floor_*`."""
    return {f'{prefix}floor_latency_us_p50': (run, 'ping', 'latency_us', 'p50'),
            f'{prefix}floor_latency_us_p99': (run, 'ping', 'latency_us', 'p99'),
            f'{prefix}floor_rate_hz': (run, 'ping', 'command_rate_hz'),
            f'{prefix}floor_deadline_miss_fraction': (run, 'ping', 'deadline_miss_fraction')}


def _loop_figures(prefix: str, run: str) -> dict:
    """The bridge's rate, deadline misses and latency p50 / p99 of the pair `run`, keyed `<prefix>rt_*`."""
    return {f'{prefix}rt_rate_hz': (run, 'bridge', 'command_rate_hz'),
            f'{prefix}rt_deadline_miss_fraction': (run, 'bridge', 'deadline_miss_fraction'),
            f'{prefix}rt_latency_us_p50': (run, 'bridge', 'latency_us', 'p50'),
            f'{prefix}rt_latency_us_p99': (run, 'bridge', 'latency_us', 'p99')}


def _node_figures(prefix: str, run: str) -> dict:
    """The controller's node path and whole tick p50 / p99 of the pair `run`, keyed `<prefix>node_*`."""
    return {f'{prefix}node_{what}_us_{q}': (run, 'controller', f'node_{what}_us', q)
            for what in ('path', 'tick') for q in ('p50', 'p99')}


# figure -> (run of loop_runs, path to it in that run's statistics); NaN where the run has none
LOOP_FIGURES = {
    **_floor_figures('', 'floor'), **_node_figures('', 'realtime_fast'), **_loop_figures('', 'realtime_fast'),
    'floor_answer_us_p50': ('floor', 'pong', 'answer_path_us', 'p50'),
    'floor_answer_us_p99': ('floor', 'pong', 'answer_path_us', 'p99'),
    'rt_period_us_p99': ('realtime_fast', 'bridge', 'command_period_us', 'p99'),
    **_loop_figures('stock_', 'realtime_stock'),
    'stock_node_path_us_p50': ('realtime_stock', 'controller', 'node_path_us', 'p50'),
    **_floor_figures('spin_', 'spin_floor'), **_loop_figures('spin_', 'realtime_fast_spin'),
    **_loop_figures('relay_', 'realtime_fast_relay'),
    'relay_client_messages': ('relay_client', 'messages'),
}
# figure -> (run, process) of the CPU fractions over the bridge's statistics window
CPU_FIGURES = {
    'controller_cpu_fraction': ('realtime_fast', 'controller'),
    'bridge_cpu_fraction': ('realtime_fast', 'bridge'),
    'stock_controller_cpu_fraction': ('realtime_stock', 'controller'),
    'spin_controller_cpu_fraction': ('realtime_fast_spin', 'controller'),
    'relay_cpu_fraction': ('realtime_fast_relay', 'relay'),
}


def run(quick: bool, duration_s: float | None, out: Path, fifo_priority: int = ROBOT_PC_FIFO_PRIORITY) -> dict:
    """Every section of the module docstring on this machine; returns the result, also written to `out`."""
    from sit_controller.bench.logging_overhead import measure_logging_overhead

    duration_s = duration_s if duration_s is not None else (3.0 if quick else 60.0)
    warmup_s = 1.0 if quick else 3.0
    domain_id = processes.domain_id('bench')
    started = time.time()
    result = run_header(quick, duration_s)
    prefix, scheduler = realtime_launch_prefix(fifo_priority)
    result['scheduler'] = scheduler             # of both nodes, in every run below
    result.update(law_figures(1000 if quick else 5000))
    with tempfile.TemporaryDirectory(prefix='sit-bench-') as tmp:
        # ticks of every 1 kHz run; statistics from accepted command 500 on
        runs = loop_runs(duration_s, warmup_s, Path(tmp), domain_id, tuple(prefix), 2 if quick else paired.ROUNDS)
        result.update(lockstep_figures(2.0 if quick else 8.0, Path(tmp) / 'lockstep', domain_id))
    result.update(loop_figures(runs))
    result['spin_before_state_us'] = SPIN_BEFORE_STATE_US
    logging = measure_logging_overhead(500 if quick else 5000)
    result.update({'logging_us_per_tick_p50': logging['median_us'], 'logging_us_per_tick_p99': logging['p99_us'],
                   'logging_dropped': logging['dropped']})
    result['details'] = {**runs, 'logging': logging}
    result['wall_time_s'] = time.time() - started
    result['machine']['load_average_at_end'] = os.getloadavg()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=float))
    return result


def run_header(quick: bool, duration_s: float) -> dict:
    """When, how and on what the benchmark ran."""
    return {'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
            'command': ' '.join(shlex.quote(a) for a in ['sit-bench', *sys.argv[1:]]),
            'machine': {'host': platform.node(), 'cpus': os.cpu_count(), 'kernel': platform.release(),
                        'python': platform.python_version(), 'processor': platform.processor() or
                        platform.machine(), 'load_average_at_start': os.getloadavg()},
            'quick': quick, 'rt_duration_s': duration_s}


def loop_runs(duration_s: float, warmup_s: float, work_dir: Path, domain_id: int, prefix: tuple[str, ...],
              rounds: int) -> dict:
    """The 1 kHz runs, each of duration_s + warmup_s ticks, in this order: the floor and the fast pair
    idle; `rounds` rounds of the floor and the fast pair awake, then loaded, each run duration_s / rounds
    + warmup_s (bench.paired); the stock pair; the floor and the fast pair polling from
    SPIN_BEFORE_STATE_US; the fast pair beside the Foxglove relay and its client. {run: its statistics}."""
    from sit_controller.bench.floor import measure as floor_measure
    ticks_s, round_ticks_s = duration_s + warmup_s, duration_s / rounds + warmup_s
    return {
        'floor': floor_measure(ticks_s, work_dir / 'floor', domain_id, prefix),
        'realtime_fast': realtime_loop('fast', ticks_s, work_dir / 'fast', domain_id, prefix),
        **{f'{condition}_rounds': paired_runs(condition, rounds, round_ticks_s, work_dir, domain_id, prefix)
           for condition in PAIRED_CONDITIONS},
        'realtime_stock': realtime_loop('stock', ticks_s, work_dir / 'stock', domain_id, prefix),
        'spin_floor': floor_measure(ticks_s, work_dir / 'spin_floor', domain_id, prefix, label='floor, spin',
                                    spin_before_state_us=SPIN_BEFORE_STATE_US),
        'realtime_fast_spin': realtime_loop('fast', ticks_s, work_dir / 'spin_fast', domain_id, prefix,
                                            label='fast, spin', spin_before_state_us=SPIN_BEFORE_STATE_US),
        **dict(zip(('realtime_fast_relay', 'relay_client'),
                   relay_loop(ticks_s, work_dir / 'relay', domain_id, prefix), strict=True)),
    }


def loop_figures(runs: dict) -> dict:
    """The headline figures of the loop runs (LOOP_FIGURES, CPU_FIGURES) and their ratios: the fast
    path's speed-up over stock, and the node pair's latency over the floor's of the same condition
    (idle, awake, loaded; sleeping, and spinning)."""
    figures = {key: figure_at(runs.get(run), *path) for key, (run, *path) in LOOP_FIGURES.items()}
    figures.update({key: runs[run]['cpu_fraction'][process] for key, (run, process) in CPU_FIGURES.items()})
    for condition in PAIRED_CONDITIONS:
        figures.update(paired.paired_figures(f'{condition}_', runs[f'{condition}_rounds']))
    figures['speedup_latency_vs_stock'] = figures['stock_rt_latency_us_p50'] / figures['rt_latency_us_p50']
    for q in ('p50', 'p99'):
        figures[f'rt_latency_over_floor_{q}'] = figures[f'rt_latency_us_{q}'] / figures[f'floor_latency_us_{q}']
        figures[f'node_path_over_floor_answer_{q}'] = figures[f'node_path_us_{q}'] / figures[f'floor_answer_us_{q}']
        figures[f'spin_rt_latency_over_floor_{q}'] = (figures[f'spin_rt_latency_us_{q}']
                                                      / figures[f'spin_floor_latency_us_{q}'])
    return figures


def main(argv: list[str] | None = None) -> int:
    """`sit-bench --out FILE`: run every benchmark and write the figures as JSON; returns the exit status."""
    parser = argparse.ArgumentParser(prog='sit-bench', description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', type=Path, required=True, help='result JSON file')
    parser.add_argument('--quick', action='store_true', help='short durations (smoke test; figures not meaningful)')
    parser.add_argument('--duration-s', type=float, default=None, help='measured ticks of each 1 kHz run, in s (60)')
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
