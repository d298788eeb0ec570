"""Soak test (`make soak`, not part of `make test`): the bridge in realtime mode and the controller
with logging on, for N minutes of wall clock, then a report.

    python -m sit_controller.bench.soak --minutes 10 --out results/soak.json

Reported (JSON, also printed):
  warm-up     until the bridge has accepted --warmup-commands commands (counted from its
              diagnostics, not a wall-clock wait that a slow start-up overruns); the window starts then
  memory      VmRSS (from /proc/<pid>/status) of each process after the warm-up and at the end,
              the growth, the peak, and the samples themselves (every --sample-s seconds)
  rate        commands the controller sent per second (its `ticks` counter between the first and
              the last diagnostics), and the bridge's accepted commands / steps per second
  deadlines   the bridge's diagnostics at the end: deadline_misses (ticks whose state no command
              followed before the next tick, if the bridge reports it), overruns, comms_violations
  log         after a clean stop (bridge SIGINT, then controller SIGINT): messages per topic in the
              bag's metadata.yaml vs the controller's ticks, and the writer's dropped counter
  pass        memory growth < 20 MB per process, rate >= 995 Hz, no lost log message

Both nodes run in their own ROS_DOMAIN_ID ($SIT_ROS_DOMAIN_ID, else one of 90..99:
sit_controller.processes) with localhost discovery; their logs go next to the JSON. Nothing here
changes how the nodes run: they are started as a user would on a robot PC, under `chrt -f 10`
where this user may (--fifo-priority 0: not; the report says which).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import yaml

from sit_controller import cell, processes
from sit_controller.contract.topics import COMMAND_TOPIC, TELEMETRY_TOPIC, own_topic
from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.paths import config_dir
from sit_controller.progress import progress
from sit_controller.ros.loop.threads import ROBOT_PC_FIFO_PRIORITY, realtime_launch_prefix

CONTROLLER_PARAMS = config_dir() / 'controller_joint_space.yaml'
MEMORY_LIMIT_MB = 20.0
RATE_MIN_HZ = 995.0


def rss_kb(pid: int) -> int | None:
    """VmRSS of a process in kB (None if it is gone)."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except (OSError, ValueError):
        return None
    return None


class SoakMonitor:
    """This process's node on the soak's domain, spun in a background thread: the nodes' latest /diagnostics
    (ros.diagnostics.DiagnosticsWatch: node name -> (monotonic time, values)) and the error recovery."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.context import Context

        from sit_controller.ros.diagnostics import DiagnosticsWatch
        from sit_controller.ros.loop.rt import ExecutorThread
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('sit_soak', context=self.context)
        self.diagnostics = DiagnosticsWatch(self.node)
        self.first: dict[str, tuple[float, dict]] = {}
        self._spinner = ExecutorThread(self.node, period_s=0.1).start()
        self._recovery_client = None          # the ErrorRecovery ActionClient, made on first use

    @property
    def latest(self) -> dict[str, tuple[float, dict]]:
        """The latest diagnostics of each node: name -> (monotonic time it arrived, its values)."""
        return self.diagnostics.latest

    def error_recovery(self, timeout_s: float = 10.0) -> bool:
        """Send the bridge's /action_server/error_recovery goal (franka_msgs/action/ErrorRecovery, what an
        operator does after a start-up violation); True if it succeeded."""
        from action_msgs.msg import GoalStatus
        from franka_msgs.action import ErrorRecovery
        from rclpy.action import ActionClient
        if self._recovery_client is None:
            self._recovery_client = ActionClient(self.node, ErrorRecovery, '/action_server/error_recovery')
        return self._spinner.send_goal(self._recovery_client, ErrorRecovery.Goal(), timeout_s) \
            == GoalStatus.STATUS_SUCCEEDED

    def mark_start(self) -> None:
        """Keep the latest diagnostics as the start of the measured window."""
        self.first = dict(self.latest)

    def close(self) -> None:
        """Stop the executor thread, destroy the node and shut down this monitor's context."""
        self._spinner.stop()
        self._spinner.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)


def _num(values: dict, key: str, default=0.0) -> float:
    try:
        return float(values.get(key, default))
    except (TypeError, ValueError):
        return default


def _values(snapshot: dict[str, tuple[float, dict]], key: str) -> dict:
    """The diagnostics values of node `key` in a SoakMonitor snapshot ({} if none arrived)."""
    return snapshot.get(key, (0, {}))[1]


def wait_for_commands(watcher: SoakMonitor, commands: int, nodes: processes.NodeGroup, timeout_s: float) -> int:
    """Until the bridge's diagnostics report `commands` accepted commands (or timeout_s; a node that
    exits: RuntimeError); returns the count reached."""
    deadline = time.monotonic() + timeout_s
    while True:
        accepted = int(_num(_values(watcher.latest, 'sim_bridge'), 'commands_accepted'))
        if accepted >= commands or time.monotonic() > deadline:
            return accepted
        if exited := nodes.exited('warming up'):
            raise RuntimeError(exited)
        time.sleep(0.1)


def run(minutes: float, out: Path, *, warmup_commands: int = 10_000, sample_s: float = 10.0,
        domain_id: int | None = None, keep_bag: bool = False, fifo_priority: int = ROBOT_PC_FIFO_PRIORITY) -> dict:
    """The soak of the module docstring; returns its report, also written to `out` (JSON). The nodes'
    logs go next to it (OUT_STEM_controller.log, OUT_STEM_bridge.log)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    domain_id = domain_id if domain_id is not None else processes.domain_id('soak')
    env = processes.ros_environment(domain_id)
    processes.use_discovery_range()          # the diagnostics watcher's participant
    work = Path(tempfile.mkdtemp(prefix='sit_soak_'))
    bag = work / 'soak_bag'
    prefix, scheduler = realtime_launch_prefix(fifo_priority)
    watcher = SoakMonitor(domain_id)
    nodes = start_nodes(env, bag, prefix, out.parent / out.stem)
    bridge, controller = nodes.nodes['bridge'], nodes.nodes['controller']
    report = report_header(minutes, domain_id, scheduler)
    try:
        report.update(warm_up(watcher, warmup_commands, nodes))
        watcher.mark_start()
        report.update(measure_window(watcher, {'bridge': bridge, 'controller': controller}, minutes, sample_s))
        report.update(stop_cleanly(watcher, bridge, controller, bag))
    finally:
        nodes.kill()
        watcher.close()
        if not keep_bag:
            shutil.rmtree(work, ignore_errors=True)
        else:
            report['bag'] = str(bag)
    report['pass'] = verdict(report)
    out.write_text(json.dumps(report, indent=2, default=str) + '\n')
    return report


def start_nodes(env: dict, bag: Path, prefix, log_stem: Path) -> processes.NodeGroup:
    """The controller first (it waits for states, logging into `bag`), then the bridge in realtime mode
    (its loop starts with commands coming); their logs LOG_STEM_<name>.log."""
    nodes = processes.NodeGroup(env, log_stem.parent, f'{log_stem.name}_')
    nodes.start('controller', cell.controller_node((CONTROLLER_PARAMS,), {
        'log.enabled': True, 'log.path': str(bag), 'diagnostics_period_s': 1.0}), prefix)
    time.sleep(3.0)
    # a 20-tick gap stops the robot and is counted (comms_violations): the default hold, like the forwarder,
    # would never report one
    nodes.start('bridge', cell.bridge_node((), {
        'mode': 'realtime', 'diagnostics_period_s': 1.0, 'on_command_loss': 'reflex_stop'}), prefix)
    return nodes


def report_header(minutes: float, domain_id: int, scheduler: str) -> dict:
    """When, how and where the soak ran."""
    return {'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
            'command': ' '.join([os.path.basename(sys.executable), '-m', 'sit_controller.bench.soak', *sys.argv[1:]]),
            'machine': {'cpus': os.cpu_count(), 'platform': platform.platform(),
                        'python': platform.python_version(), 'processor': platform.processor() or
                        platform.machine(), 'load_average_at_start': os.getloadavg()},
            'minutes': minutes, 'domain_id': domain_id, 'scheduler': scheduler}


def warm_up(watcher: SoakMonitor, commands: int, nodes) -> dict:
    """Until the bridge has accepted `commands` commands. A communication_constraints_violation during
    start-up (first ticks slow) is recovered once, as an operator would, and reported; violations
    during the measured window are counted by window_figures."""
    report = {'warmup_commands': wait_for_commands(watcher, commands, nodes, 60.0 + commands / 100),
              'start_up_violation_recovered': False}
    if _values(watcher.latest, 'sim_bridge').get('comms_violation') == 'True':
        report['start_up_violation_recovered'] = watcher.error_recovery()
        time.sleep(3.0)
    return report


def measure_window(watcher: SoakMonitor, nodes: dict[str, processes.NodeProcess], minutes: float,
                   sample_s: float) -> dict:
    """The measured window (from watcher.mark_start): memory sampled for `minutes`, then one more
    diagnostics round; memory, rates and deadline figures ('aborted' if a node exited)."""
    pids = {name: node.pid for name, node in nodes.items()}
    rss_start = {name: rss_kb(pid) for name, pid in pids.items()}
    samples, aborted = sample_memory(pids, list(nodes.values()), minutes, sample_s)
    rss_end = {name: rss_kb(pid) for name, pid in pids.items()}
    report: dict = {'aborted': 'a node exited during the run'} if aborted else {}
    time.sleep(1.5)                               # one more diagnostics round
    report['load_average_at_end'] = os.getloadavg()
    report['memory'] = {name: memory_figures(rss_start[name], rss_end[name], samples[name]) for name in pids}
    report.update(window_figures(watcher.first, dict(watcher.latest)))
    return report


def sample_memory(pids: dict[str, int], nodes, minutes: float, sample_s: float) -> tuple[dict[str, list[int]], bool]:
    """VmRSS (kB) of each process every sample_s for `minutes`, with a progress bar; (the samples,
    whether a node exited before the end)."""
    samples: dict[str, list[int]] = {name: [] for name in pids}
    t_start = time.monotonic()
    deadline = t_start + minutes * 60.0
    with progress(total=round(minutes * 60.0), desc='soak', unit='s',
                  bar_format='{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]'
                             '{postfix}') as bar:
        while time.monotonic() < deadline:
            time.sleep(min(sample_s, max(deadline - time.monotonic(), 0.0)))
            for name, pid in pids.items():
                value = rss_kb(pid)
                if value is not None:
                    samples[name].append(value)
            bar.update(min(time.monotonic(), deadline) - t_start - bar.n)
            bar.set_postfix({f'{name}_MB': round(values[-1] / 1024, 1) for name, values in samples.items() if values})
            if not all(node.alive() for node in nodes):
                return samples, True
    return samples, False


def memory_figures(rss_start_kb: int | None, rss_end_kb: int | None, samples_kb: list[int]) -> dict:
    """One process's VmRSS over the window in MB: start, end, growth, peak and every sample."""
    return {
        'rss_start_mb': rss_start_kb / 1024 if rss_start_kb else None,
        'rss_end_mb': rss_end_kb / 1024 if rss_end_kb else None,
        'growth_mb': (rss_end_kb - rss_start_kb) / 1024 if rss_start_kb and rss_end_kb else None,
        'peak_mb': max(samples_kb) / 1024 if samples_kb else None,
        'samples_mb': [round(kb / 1024, 2) for kb in samples_kb],   # every --sample-s: linear or a plateau
    }


def window_figures(first: dict[str, tuple[float, dict]], last: dict[str, tuple[float, dict]]) -> dict:
    """From the diagnostics at the window's start and end: the counters' rates (per s), the last
    diagnostics of both nodes, and the bridge's deadline counters (over the window, and at the end)."""
    rates = {}
    for key, counter in (('sit_controller', 'ticks'), ('sim_bridge', 'commands_accepted'),
                         ('sim_bridge', 'steps')):
        if key in first and key in last:
            (t0, v0), (t1, v1) = first[key], last[key]
            rates[f'{key}.{counter}_per_s'] = (_num(v1, counter) - _num(v0, counter)) / max(t1 - t0, 1e-9)
    bridge_start, bridge_end = _values(first, 'sim_bridge'), _values(last, 'sim_bridge')
    return {
        'rate': rates,
        'bridge_diagnostics_end': bridge_end,
        'controller_diagnostics_end': _values(last, 'sit_controller'),
        'deadlines_during_window': {key: _num(bridge_end, key) - _num(bridge_start, key) for key in
                                    ('deadline_misses', 'overruns', 'comms_violations', 'steps')},
        'deadlines': {key: bridge_end.get(key) for key in
                      ('deadline_misses', 'overruns', 'comms_violations', 'consecutive_missed_ticks',
                       'real_time_factor', 'latency_us_p50', 'latency_us_p99') if key in bridge_end},
    }


def stop_cleanly(watcher: SoakMonitor, bridge: processes.NodeProcess, controller: processes.NodeProcess,
                 bag: Path) -> dict:
    """The bridge first (no more states), one diagnostics round, then the controller (its bag
    finalized); both exit codes and the log's completeness against the last ticks count."""
    report = {'bridge_exit_code': bridge.stop(timeout_s=30.0)}
    time.sleep(2.5)
    final = _values(watcher.latest, 'sit_controller')
    ticks = int(_num(final, 'ticks'))
    report['controller_exit_code'] = controller.stop(timeout_s=30.0)
    report['log'] = log_completeness(bag, ticks, final)
    return report


def verdict(report: dict) -> dict[str, bool]:
    """The pass criteria: memory growth under MEMORY_LIMIT_MB per process, rate >= RATE_MIN_HZ, no lost log message."""
    mem_ok = all(m['growth_mb'] is not None and m['growth_mb'] < MEMORY_LIMIT_MB for m in report['memory'].values())
    rate = report['rate'].get('sit_controller.ticks_per_s', 0.0)
    return {'memory_growth_under_20_mb': mem_ok, 'rate_at_least_995_hz': rate >= RATE_MIN_HZ,
            'no_lost_log_messages': bool(report['log'].get('complete'))}


def log_completeness(bag: Path, ticks: int, final_diagnostics: dict) -> dict:
    """Bag message counts (metadata.yaml) against the controller's ticks; dropped must be 0.

    Every state answered is one telemetry row and one command; the node's zero commands (counted in
    `zero_commands`, e.g. the stale-state zero when the bridge stops) are logged too, plus the
    shutdown zero sent after the last diagnostics."""
    result: dict = {'ticks': ticks, 'dropped_reported': final_diagnostics.get('log_dropped_messages'),
                    'log_error': final_diagnostics.get('log_error', '')}
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    except (OSError, KeyError, TypeError, yaml.YAMLError) as err:
        result.update(complete=False, error=f'no finalized bag: {err}')
        return result
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}
    custom = info.get('custom_data') or {}
    dropped = int(custom.get('sit_controller.dropped_messages', 0))
    telemetry = counts.get(own_topic(CONTROLLER_NODE_NAME, TELEMETRY_TOPIC), 0)
    commands = counts.get(COMMAND_TOPIC, 0)
    zeros = int(final_diagnostics.get('zero_commands', 0))
    result.update(counts=counts, dropped_in_bag=dropped, size_mb=sum(
        f.stat().st_size for f in bag.iterdir()) / 2**20,
        zero_commands=zeros,
        complete=dropped == 0 and telemetry == ticks and commands == ticks + zeros + 1 and not result['log_error'])
    return result


def main(argv: list[str] | None = None) -> int:
    """`sit-soak --minutes M --out FILE`: the soak run and its report; returns 0 if the verdict passes."""
    parser = argparse.ArgumentParser(prog='sit-soak', description=__doc__.split('\n\n')[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--out', type=Path, default=Path('results/soak.json'))
    parser.add_argument('--warmup-commands', type=int, default=10_000,
                        help='the measured window starts once the bridge has accepted this many commands')
    parser.add_argument('--sample-s', type=float, default=10.0)
    parser.add_argument('--domain-id', type=int)
    parser.add_argument('--keep-bag', action='store_true')
    parser.add_argument('--fifo-priority', type=int, default=ROBOT_PC_FIFO_PRIORITY,
                        help='start both nodes under chrt -f PRIORITY where permitted (0: SCHED_OTHER); '
                             f'default {ROBOT_PC_FIFO_PRIORITY}')
    args = parser.parse_args(argv)
    report = run(args.minutes, args.out, warmup_commands=args.warmup_commands, sample_s=args.sample_s,
                 domain_id=args.domain_id, keep_bag=args.keep_bag, fifo_priority=args.fifo_priority)
    shown = ('scheduler', 'memory', 'rate', 'deadlines', 'deadlines_during_window', 'log', 'pass')
    print(json.dumps({k: report[k] for k in shown if k in report}, indent=2, default=str))
    return 0 if all(report['pass'].values()) else 1


if __name__ == '__main__':
    sys.exit(main())
