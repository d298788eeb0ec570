"""Two node processes against each other for one measured run of sit-bench (the controller and the
bridge, or the two ends of the middleware-floor probe), in one of three conditions (`Condition`):

    idle     nothing else runs: the cores sleep between ticks (on this VM: idle vCPUs the host deschedules)
    awake    one busy process per core, pinned to it, at SCHED_IDLE: it runs only when nothing else
             wants the core, so it never takes time from the pair, but the core never goes idle (a
             robot PC with the performance governor, C-states off or idle=poll; docs/realtime.md)
    loaded   one busy SCHED_OTHER process per core, nice 0, unpinned: competing work (a camera
             driver, a planner) that the pair must win against

The answering process (the controller's role) starts first, then the measuring one (the bridge's
role), which runs a counted number of ticks and writes its loop statistics
(sim_bridge.loop_stats.LoopStatistics.summary) as JSON. The CPU time of both processes is sampled
from /proc while they run and read at the measuring side's statistics window (`window_ns`, CLOCK_MONOTONIC,
from its accepted command 500 on), so the CPU fractions cover the same counted window as the
latencies, never a wall-clock warm-up.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from enum import StrEnum
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sit_controller import processes


class Condition(StrEnum):
    """What runs beside the pair (module docstring)."""

    IDLE = 'idle'
    AWAKE = 'awake'
    LOADED = 'loaded'


# the busy process of each condition, whatever policy sit-bench itself runs under (`chrt` is inherited)
BUSY_PROGRAMS = {
    Condition.AWAKE: 'import os, sys\nos.sched_setaffinity(0, {int(sys.argv[1])})\n'
                     'os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))\nwhile True:\n    pass\n',
    Condition.LOADED: 'import os\nos.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))\nwhile True:\n    pass\n',
}
START_ANSWERING_S = 1.5             # the answering side's subscription exists before the first state


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s), from /proc/<pid>/stat."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class CpuSampler:
    """CPU seconds of some processes against time.monotonic_ns(), every period_s, in a thread;
    `fraction(start_ns, end_ns)` interpolates them: CPU time / wall time over that window."""

    def __init__(self, pids: dict[str, int], period_s: float = 0.05):
        self.pids = pids
        self.times_ns: list[int] = []
        self.cpu_s: dict[str, list[float]] = {name: [] for name in pids}
        self._stop = threading.Event()
        self._period_s = period_s
        self._thread = threading.Thread(target=self._run, name='cpu-sampler', daemon=True)

    def start(self) -> CpuSampler:
        """Start the sampling thread; returns self."""
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                values = {name: cpu_seconds(pid) for name, pid in self.pids.items()}
            except (OSError, IndexError, ValueError):      # a process has exited
                return
            self.times_ns.append(time.monotonic_ns())
            for name, value in values.items():
                self.cpu_s[name].append(value)
            self._stop.wait(self._period_s)

    def stop(self) -> None:
        """Stop the sampling thread (joined for at most 2 s)."""
        self._stop.set()
        self._thread.join(2.0)

    def fraction(self, start_ns: int, end_ns: int) -> dict[str, float]:
        """Per process: CPU seconds / wall seconds over [start_ns, end_ns], interpolated between samples (nan if <
        2)."""
        if len(self.times_ns) < 2 or end_ns <= start_ns:
            return {name: float('nan') for name in self.pids}
        t = np.asarray(self.times_ns, dtype=float)
        return {name: float(np.diff(np.interp([start_ns, end_ns], t, values))[0] / ((end_ns - start_ns) * 1e-9))
                for name, values in self.cpu_s.items()}


def start_load(condition: Condition) -> list[subprocess.Popen]:
    """The busy processes of `condition`, one per CPU this process may run on (the awake ones pinned
    one to each), each in its own process group; none for Condition.IDLE."""
    if condition == Condition.IDLE:
        return []
    program = BUSY_PROGRAMS[condition]
    return [subprocess.Popen([sys.executable, '-c', program, str(cpu)], start_new_session=True)
            for cpu in sorted(os.sched_getaffinity(0))]


def stop_load(load: list[subprocess.Popen]) -> None:
    """Kill the load processes and reap them."""
    for proc in load:
        proc.kill()
        proc.wait()


def run_pair(label: str, answering: tuple[str, list[str]], measuring: tuple[str, list[str]], results: Path,
             expected_s: float, work_dir: Path, env: dict, condition: Condition = Condition.IDLE,
             answering_results: Path | None = None, beside: tuple[str, list[str]] | None = None) -> dict:
    """Start `answering` (name, argv), then `measuring` (name, argv, which writes `results` when its
    counted ticks are done, in about expected_s), in `condition` (its busy processes started after
    the answering side, stopped with the pair); stop both (SIGINT). Returns {measuring name: its
    results, answering name: its results file or {}, 'cpu_fraction': {name: CPU / wall over the
    statistics window}, 'exit_codes', 'condition', 'load_processes'}.
    beside (name, argv): a third process (e.g. the Foxglove relay) started after the answering one,
    stopped with them, its CPU fraction sampled too."""
    work_dir.mkdir(parents=True, exist_ok=True)
    (answer_name, answer_argv), (measure_name, measure_argv) = answering, measuring
    load: list[subprocess.Popen] = []
    nodes = processes.NodeGroup(env, work_dir)
    sampler = None
    try:
        nodes.launch(answer_name, answer_argv)
        if beside is not None:
            nodes.launch(*beside)
        time.sleep(START_ANSWERING_S)
        load = start_load(condition)
        measuring_node = nodes.launch(measure_name, measure_argv)
        sampler = CpuSampler({p.name: p.pid for p in nodes.nodes.values()}).start()
        started = time.monotonic()
        limit_s = expected_s + 60.0
        with tqdm(total=round(expected_s), desc=label, unit='s', disable=None, leave=False) as progress:
            while not results.exists():
                if exited := nodes.exited(f'{measure_name} ran its ticks'):
                    raise RuntimeError(exited)
                elapsed = time.monotonic() - started
                if elapsed > limit_s:
                    raise RuntimeError(f'{measure_name} wrote no results in {limit_s:.0f} s:\n{measuring_node.tail()}')
                progress.update(min(round(elapsed), progress.total) - progress.n)
                time.sleep(0.1)
        sampler.stop()
    finally:
        if sampler is not None:
            sampler.stop()
        stop_load(load)
        codes = nodes.stop(reverse=True)
    measured = json.loads(results.read_text())
    answered = {}
    if answering_results is not None and answering_results.exists():
        answered = json.loads(answering_results.read_text())
    return {measure_name: measured, answer_name: answered,
            'cpu_fraction': sampler.fraction(*measured['window_ns']), 'exit_codes': codes,
            'condition': str(condition), 'load_processes': len(load)}
