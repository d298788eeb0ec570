"""The loop statistics the bridge and the floor probe share (sim_bridge.loop_stats), on given
timestamps: latency = state publish -> first command after it, counted window, deadline misses;
and the bench's CPU fraction read over that window (bench.pair.CpuSampler)."""
import pytest

pytest.importorskip('rclpy')
from sim_bridge.loop_stats import LoopStatistics
from sit_controller.bench.pair import CpuSampler

MS = 1_000_000


def test_statistics_count_from_the_command_that_ends_the_warmup():
    stats = LoopStatistics(warmup_commands=3)
    t = 0
    for _ in range(3):                      # warm-up: answered 200 us after each publish, not counted
        stats.state_published(t)
        stats.command_accepted(t + 200_000)
        stats.tick_closed(True)
        t += MS
    assert stats.open and stats.latency.count == 0 and stats.counts['ticks'] == 0
    stats.state_published(t)                # in the window: answered after 300 us
    stats.command_accepted(t + 300_000)
    stats.tick_closed(True)
    stats.state_published(t + MS)           # not answered before the next tick: one miss
    stats.tick_closed(False)
    stats.state_published(t + 2 * MS)       # one command answers both pending states
    stats.command_accepted(t + 2 * MS + 100_000)
    stats.tick_closed(True)
    summary = stats.summary()
    # the command that opens the window is its first (the bridge's definition since issue 15)
    assert summary['ticks'] == 3 and summary['commands'] == 3 and summary['deadline_misses'] == 1
    assert summary['deadline_miss_fraction'] == pytest.approx(1 / 3)
    assert sorted(stats.latency.values().tolist()) == [100_000, 300_000, 1_100_000]
    assert summary['window_ns'] == [t, t + 2 * MS + 100_000]
    assert summary['command_rate_hz'] == pytest.approx(3 / ((2 * MS + 100_000) * 1e-9))


def test_no_command_no_window():
    stats = LoopStatistics(warmup_commands=1)
    stats.state_published(0)
    stats.tick_closed(False)               # before the window: not a miss
    summary = stats.summary()
    assert summary['ticks'] == 0 and summary['deadline_misses'] == 0 and summary['latency_us'] is None


def test_cpu_fraction_is_interpolated_over_the_window():
    sampler = CpuSampler({'a': 0})
    sampler.times_ns = [0, 1_000_000_000, 2_000_000_000]
    sampler.cpu_s = {'a': [0.0, 0.5, 0.7]}
    assert sampler.fraction(500_000_000, 1_500_000_000)['a'] == pytest.approx(0.35)
