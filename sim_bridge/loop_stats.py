"""The 1 kHz loop as the state publisher sees it: its statistics and its wait for the next tick.

Shared by the bridge (sim_bridge.bridge_node) and the middleware-floor probe
(sit_controller.bench.floor), so that both are measured with the same definitions:

    latency        for each state k published in the window: its publish -> the first command
                   accepted after it (ns)
    command period between accepted commands; tick period between state publishes (ns)
    deadline miss  a tick whose state no command followed before the next tick
    window         from accepted command `warmup_commands` on (counted, never a wall-clock warm-up:
                   a wall-clock window does not open on a fast machine's short run) to the last command

All times are CLOCK_MONOTONIC ns (`time.monotonic_ns()`, the same clock in every process of the
machine: a benchmark may line up its own samples with `window_ns`).
"""
from __future__ import annotations

import json
import math
import os
import time
from collections import Counter
from pathlib import Path

from sit_controller.ros.loop.rt import SampleRing
from sit_controller.stats import percentile_summary

STATS_WARMUP_COMMANDS = 500        # the statistics start at this accepted command
SPIN_NS = 30_000                   # wait_for_tick: sleep (in rcl_wait) until 30 us before the tick, then poll
MAX_PENDING = 1000                 # states awaiting their first command (a stopped peer: bounded)


def wait_for_tick(waiter, take, next_tick_ns: int) -> None:
    """Until next_tick_ns: sleep in rcl_wait (GIL released; a command wakes it, then `take()`)
    until SPIN_NS before it, then poll `take()`; once more at the tick. 1 kHz without busy-waiting a
    core, and a command taken within a few us of its arrival."""
    clock = time.monotonic_ns
    while (remaining := next_tick_ns - clock()) > SPIN_NS:
        waiter.wait(remaining - SPIN_NS)
        take()
    while clock() < next_tick_ns:
        take()
    take()


class LoopStatistics:
    """Counts and samples of one loop (module docstring); `summary()` for the results JSON."""

    def __init__(self, warmup_commands: int = STATS_WARMUP_COMMANDS):
        self.warmup_commands = warmup_commands
        self.latency = SampleRing()
        self.command_period = SampleRing()
        self.tick_period = SampleRing()
        self.accepted = 0                 # every accepted command, the warm-up included
        self.counts = Counter()           # ticks, commands, deadline_misses: inside the window
        self.from_ns: int | None = None   # the window opened at this accepted command (ns)
        self.window_ns = [0, 0]           # first state publish, last command inside the window
        self._pending_ns: list[int] = []  # publish times of states no command has followed yet
        self._last_publish_ns = 0
        self._last_command_ns = 0

    @property
    def open(self) -> bool:
        """Whether the measured window has opened (after warmup_commands accepted commands)."""
        return self.from_ns is not None

    def state_published(self, now_ns: int) -> None:
        """State k left this process at now_ns (taken just before the publish call)."""
        if self.from_ns is not None and now_ns >= self.from_ns:
            if self._last_publish_ns >= self.from_ns:
                self.tick_period.add(now_ns - self._last_publish_ns)
            if not self.window_ns[0]:
                self.window_ns[0] = now_ns
            self.counts['ticks'] += 1
        self._last_publish_ns = now_ns
        if len(self._pending_ns) < MAX_PENDING:
            self._pending_ns.append(now_ns)

    def command_accepted(self, now_ns: int) -> None:
        """A command taken at now_ns: it answers every state published since the last one."""
        self.accepted += 1
        if self.from_ns is None and self.accepted >= self.warmup_commands:
            self.from_ns = now_ns
        if self.from_ns is not None:
            if self._last_command_ns >= self.from_ns:
                self.command_period.add(now_ns - self._last_command_ns)
            for published_ns in self._pending_ns:
                if published_ns >= self.from_ns:
                    self.latency.add(now_ns - published_ns)
            self.counts['commands'] += 1
            self.window_ns[1] = now_ns
        self._pending_ns.clear()
        self._last_command_ns = now_ns

    def tick_closed(self, answered: bool) -> None:
        """The tick is over (the next state is due): unanswered, it is a deadline miss if its state
        was published inside the window. Call it only while commands are expected."""
        if not answered and self.from_ns is not None and self._last_publish_ns >= self.from_ns:
            self.counts['deadline_misses'] += 1

    def summary(self) -> dict:
        """ticks, commands, window_s / window_ns, command_rate_hz, deadline_misses (+ fraction of the
        ticks), and percentile summaries (us) of latency, command period and tick period."""
        commands, ticks = self.counts['commands'], self.counts['ticks']
        window_s = max(self.window_ns[1] - self.window_ns[0], 1) * 1e-9
        result = {'ticks': ticks, 'commands': commands, 'window_s': window_s if commands else 0.0,
                  'window_ns': list(self.window_ns),
                  'command_rate_hz': commands / window_s if commands > 1 else 0.0,
                  'deadline_misses': self.counts['deadline_misses'],
                  'deadline_miss_fraction': self.counts['deadline_misses'] / ticks if ticks else math.nan}
        for key, ring in (('latency_us', self.latency), ('command_period_us', self.command_period),
                          ('tick_period_us', self.tick_period)):
            values = ring.values()
            result[key] = percentile_summary(values / 1e3) if values.size else None
        return result


def write_results_json(path: Path, document: dict) -> None:
    """Write then rename: a benchmark polling for the file never reads half of it."""
    partial = path.with_name(path.name + '.partial')
    partial.write_text(json.dumps(document, indent=1))
    os.replace(partial, path)
