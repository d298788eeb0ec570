"""The floor and the fast pair in paired rounds, for sit-bench's awake and loaded conditions.

This VM's speed drifts on the scale of a run: five consecutive identical floor/pair runs of 10 s
(2026-12-18, awake) gave floor p50s of 164-232 us and loop-over-floor p50 ratios of 0.78-1.17,
so a ratio of one floor run and one pair run a minute apart measures the drift as much as the
pair. Each condition therefore runs `rounds` rounds, each a floor run and a pair run of 1/rounds
of the ticks, in alternating order (floor first in even rounds, pair first in odd ones: a drift
that slows every later run raises the ratio of the one kind of round as much as it lowers the
other's, and an even number of rounds has as many of each), and its figures compare each pair run
with the floor run of its own round:

    <c>_rt_latency_over_floor_pNN    the median over the rounds of (pair pNN / floor pNN) of the round
                                     (its rounds, in order: <c>_rt_latency_over_floor_pNN_rounds)
    <c>_floor_latency_us_pNN, <c>_rt_latency_us_pNN, <c>_node_path_us_pNN, <c>_node_tick_us_pNN
                                     the median over the rounds of each run's percentile
    <c>_floor_answer_us_pNN          the median over the rounds of the floor's answering end's state taken
                                     -> reply published (the node path's counterpart: the take and the
                                     publish, none of our work)
    <c>_node_path_over_floor_answer_pNN   the median over the rounds of (node path pNN / floor answer
                                     pNN) of the round: what our work adds to the answering end alone,
                                     without the two middleware transits and their noise
    <c>_floor_deadline_miss_fraction, <c>_rt_deadline_miss_fraction
                                     every round's misses over every round's ticks
    <c>_rt_rate_hz, <c>_controller_cpu_fraction   the median over the rounds
"""
from __future__ import annotations

import math
import statistics
from pathlib import Path

from sit_controller.stats import figure_at

ROUNDS = 8                     # even: as many rounds with the floor first as with the pair first
# the keys of paired_figures, each after the condition's prefix
FIGURES = (*(f'{what}_{q}' for q in ('p50', 'p99') for what in (
               'floor_latency_us', 'rt_latency_us', 'rt_latency_over_floor', 'node_path_us', 'node_tick_us',
               'floor_answer_us', 'node_path_over_floor_answer')),
           'rt_latency_over_floor_p50_rounds', 'rt_latency_over_floor_p99_rounds', 'floor_deadline_miss_fraction',
           'rt_deadline_miss_fraction', 'rt_rate_hz', 'controller_cpu_fraction', 'processes')


def round_order(k: int) -> tuple[str, str]:
    """The runs of round k in the order they run: ('floor', 'pair') in even rounds, reversed in odd ones."""
    return ('floor', 'pair') if k % 2 == 0 else ('pair', 'floor')


def paired_runs(condition: str, rounds: int, ticks_s: float, work_dir: Path, domain_id: int,
                prefix: tuple[str, ...]) -> list[dict]:
    """`rounds` rounds of the floor and the fast pair in condition (round_order), ticks_s each:
    [{'floor', 'pair'}]."""
    from sit_controller.bench.cli import realtime_loop
    from sit_controller.bench.floor import measure as floor_measure
    runs = {'floor': lambda k: floor_measure(ticks_s, work_dir / f'{condition}_floor_{k}', domain_id, prefix,
                                             condition, label=f'floor, {condition} {k + 1}/{rounds}'),
            'pair': lambda k: realtime_loop('fast', ticks_s, work_dir / f'{condition}_{k}', domain_id, prefix,
                                            condition, label=f'fast, {condition} {k + 1}/{rounds}')}
    return [{kind: runs[kind](k) for kind in round_order(k)} for k in range(rounds)]


def _median(values: list[float]) -> float:
    return statistics.median(values) if values and not any(math.isnan(v) for v in values) else math.nan


def paired_figures(prefix: str, rounds: list[dict]) -> dict:
    """The figures of one condition's rounds (module docstring), keyed `<prefix>...`."""
    floors = [r['floor']['ping'] for r in rounds]
    pairs = [r['pair']['bridge'] for r in rounds]
    nodes = [r['pair']['controller'] for r in rounds]
    figures: dict = {}
    for q in ('p50', 'p99'):
        floor = [figure_at(s, 'latency_us', q) for s in floors]
        loop = [figure_at(s, 'latency_us', q) for s in pairs]
        ratios = [a / b for a, b in zip(loop, floor, strict=True)]
        figures[f'{prefix}floor_latency_us_{q}'] = _median(floor)
        figures[f'{prefix}rt_latency_us_{q}'] = _median(loop)
        figures[f'{prefix}rt_latency_over_floor_{q}'] = _median(ratios)
        figures[f'{prefix}rt_latency_over_floor_{q}_rounds'] = ratios
        node_path = [figure_at(n, 'node_path_us', q) for n in nodes]
        answer = [figure_at(r['floor'].get('pong'), 'answer_path_us', q) for r in rounds]
        figures[f'{prefix}node_path_us_{q}'] = _median(node_path)
        figures[f'{prefix}node_tick_us_{q}'] = _median([figure_at(n, 'node_tick_us', q) for n in nodes])
        figures[f'{prefix}floor_answer_us_{q}'] = _median(answer)
        figures[f'{prefix}node_path_over_floor_answer_{q}'] = _median(
            [a / b for a, b in zip(node_path, answer, strict=True)])
    for who, runs in (('floor', floors), ('rt', pairs)):
        ticks = sum(s['ticks'] for s in runs)
        figures[f'{prefix}{who}_deadline_miss_fraction'] = (sum(s['deadline_misses'] for s in runs) / ticks
                                                            if ticks else math.nan)
    figures[f'{prefix}rt_rate_hz'] = _median([s['command_rate_hz'] for s in pairs])
    figures[f'{prefix}controller_cpu_fraction'] = _median([r['pair']['cpu_fraction']['controller'] for r in rounds])
    figures[f'{prefix}processes'] = rounds[0]['pair']['load_processes']
    return figures
