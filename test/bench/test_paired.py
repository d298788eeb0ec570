"""bench.paired: a condition's ratio compares each pair run with the floor run of its own round, so
a machine that drifts between rounds does not move it; misses are pooled over every round's ticks;
the figures are exactly the keys it names."""
import math

import pytest

from sit_controller.bench import paired


def stats(p50: float, p99: float, misses: int, ticks: int) -> dict:
    return {'latency_us': {'p50': p50, 'p99': p99}, 'deadline_misses': misses, 'ticks': ticks,
            'deadline_miss_fraction': misses / ticks, 'command_rate_hz': 1000.0}


def rounds(speeds, loop_over_floor, ticks=(12_000, 3_000, 12_000)):
    """One round per machine speed: the floor's latencies scale with it, the pair's are its round's
    loop_over_floor times the floor's."""
    return [{'floor': {'ping': stats(150.0 * s, 400.0 * s, 1, n),
                       'pong': {'answer_path_us': {'p50': 25.0 * s, 'p99': 60.0 * s}}},
             'pair': {'bridge': stats(150.0 * s * r, 400.0 * s * r, 3, n),
                      'controller': {'node_path_us': {'p50': 30.0 * s, 'p99': 90.0 * s},
                                     'node_tick_us': {'p50': 60.0 * s, 'p99': 150.0 * s}},
                      'cpu_fraction': {'controller': 0.3 * s}, 'load_processes': 2}}
            for s, r, n in zip(speeds, loop_over_floor, ticks, strict=True)]


def test_the_ratio_is_each_round_against_its_own_floor_whatever_the_drift():
    figures = paired.paired_figures('awake_', rounds((1.0, 1.6, 0.8), (1.30, 1.02, 1.04)))
    assert figures['awake_rt_latency_over_floor_p50'] == pytest.approx(1.04)
    assert figures['awake_rt_latency_over_floor_p99'] == pytest.approx(1.04)
    assert figures['awake_rt_latency_over_floor_p50_rounds'] == pytest.approx([1.30, 1.02, 1.04])
    # the median pair run over the median floor run mixes rounds: it would say 1.30
    assert figures['awake_rt_latency_us_p50'] / figures['awake_floor_latency_us_p50'] == pytest.approx(1.30)
    assert figures['awake_floor_latency_us_p50'] == pytest.approx(150.0)
    assert figures['awake_node_path_us_p99'] == pytest.approx(90.0)
    assert figures['awake_node_path_over_floor_answer_p50'] == pytest.approx(30.0 / 25.0)
    assert figures['awake_floor_answer_us_p99'] == pytest.approx(60.0)


def test_misses_are_pooled_over_the_ticks_of_every_round():
    figures = paired.paired_figures('loaded_', rounds((1.0, 1.0, 1.0), (1.0, 1.0, 1.0)))
    assert figures['loaded_rt_deadline_miss_fraction'] == pytest.approx(9 / 27_000)     # not the mean of 3 fractions
    assert figures['loaded_floor_deadline_miss_fraction'] == pytest.approx(3 / 27_000)


def test_the_figures_are_the_keys_it_names():
    runs = rounds((1.0, 1.2, 0.9), (1.1, 1.1, 1.1))
    assert set(paired.paired_figures('awake_', runs)) == {f'awake_{suffix}' for suffix in paired.FIGURES}


def test_a_missing_run_figure_is_nan():
    runs = rounds((1.0, 1.2, 0.9), (1.1, 1.1, 1.1))
    runs[1]['pair']['controller'] = {}                      # a controller that wrote no node path
    assert math.isnan(paired.paired_figures('awake_', runs)['awake_node_path_us_p50'])


def test_alternating_rounds_cancel_a_drift_that_slows_every_later_run():
    """Runs in round_order on a machine 3 % slower at each run: a floor-first round reads the pair
    3 % slow, a pair-first one 3 % fast, and over an even number of rounds the median,
    r (d + 1/d) / 2, is within 0.05 % of the true ratio r (floor first in every round: 3 % off)."""
    true_ratio, drift = 1.10, 1.03
    assert paired.ROUNDS % 2 == 0
    assert [paired.round_order(k) for k in range(3)] == [('floor', 'pair'), ('pair', 'floor'), ('floor', 'pair')]
    slowdown = iter(drift ** i for i in range(2 * paired.ROUNDS))
    runs = [{kind: next(slowdown) for kind in paired.round_order(k)} for k in range(paired.ROUNDS)]
    # the helper's rounds at the floor runs' speeds, each pair run true_ratio times its own speed
    rounds_ = rounds([run['floor'] for run in runs], [true_ratio * run['pair'] / run['floor'] for run in runs],
                     ticks=(1000,) * paired.ROUNDS)
    figures = paired.paired_figures('awake_', rounds_)
    assert figures['awake_rt_latency_over_floor_p50_rounds'] == pytest.approx(
        [true_ratio * drift, true_ratio / drift] * (paired.ROUNDS // 2))
    assert figures['awake_rt_latency_over_floor_p50'] == pytest.approx(true_ratio, rel=5e-4)
    assert figures['awake_rt_latency_over_floor_p99'] == pytest.approx(true_ratio, rel=5e-4)
