"""rt.PeriodicTake, the fast loop's wait, on a scripted clock and waiter (no ROS): without a spin it
sleeps in wait() for the caller's timeout; with one it sleeps until spin_before_ns before the next
message is due, then polls take() for it, gives up a period after it was due and sleeps again. The
clock moves only when the loop waits or yields, so every count below is exact on any machine."""
from types import SimpleNamespace

import pytest

from sit_controller.ros.loop import rt
from sit_controller.ros.loop.rt import PeriodicTake

PERIOD_NS = 2_000_000
TIMEOUT_NS = 10_000_000
YIELD_NS = 100_000          # the scripted cost of one sched_yield


class ScriptedLoop:
    """The clock, the waiter and sched_yield of one PeriodicTake: wait(timeout) records the timeout
    and advances the clock by it (as rcl_wait with nothing to wake it); take() returns the next item
    of `script` (None: nothing there) and costs no time; sched_yield() advances the clock YIELD_NS."""

    def __init__(self, script):
        self.script = list(script)
        self.now_ns = 0
        self.waits: list[int] = []
        self.takes = 0
        self.yields = 0

    def monotonic_ns(self) -> int:
        return self.now_ns

    def wait(self, timeout_ns: int) -> None:
        self.waits.append(timeout_ns)
        self.now_ns += max(timeout_ns, 0)

    def take(self):
        self.takes += 1
        return self.script.pop(0) if self.script else None

    def sched_yield(self) -> None:
        self.yields += 1
        self.now_ns += YIELD_NS


@pytest.fixture
def scripted(monkeypatch):
    """scripted(script) -> a ScriptedLoop that is rt's clock and sched_yield for this test."""
    def make(script) -> ScriptedLoop:
        loop = ScriptedLoop(script)
        monkeypatch.setattr(rt, 'time', SimpleNamespace(monotonic_ns=loop.monotonic_ns))
        monkeypatch.setattr(rt, 'os', SimpleNamespace(sched_yield=loop.sched_yield))
        return loop
    return make


def test_without_a_spin_each_call_waits_for_the_callers_timeout_then_takes_once(scripted):
    loop = scripted([b'a', None, b'b'])
    take = PeriodicTake(loop, PERIOD_NS, 0)
    assert [take.next(TIMEOUT_NS) for _ in range(3)] == [b'a', None, b'b']
    assert loop.waits == [TIMEOUT_NS] * 3 and loop.takes == 3 and loop.yields == 0


def test_with_a_spin_it_sleeps_until_spin_before_ns_ahead_of_due_then_polls_until_the_message(scripted):
    loop = scripted([b'a', None, None, None, b'b'])
    take = PeriodicTake(loop, PERIOD_NS, spin_before_ns=500_000)
    assert take.next(TIMEOUT_NS) == b'a'                     # nothing due yet: an ordinary wait
    assert take.next(TIMEOUT_NS) == b'b'
    # slept until the spin started (due = a's take + one period), not for the caller's timeout
    assert loop.waits == [TIMEOUT_NS, PERIOD_NS - 500_000]
    assert loop.takes == 5 and loop.yields == 2              # then polled, yielding between takes


def test_a_poll_gives_up_one_period_after_due(scripted):
    loop = scripted([b'a'])                                  # then nothing, ever
    take = PeriodicTake(loop, PERIOD_NS, spin_before_ns=PERIOD_NS // 2)
    assert take.next(TIMEOUT_NS) == b'a'
    assert take.next(TIMEOUT_NS) is None
    # the poll ran from spin start (due - PERIOD / 2) to give-up (due + PERIOD)
    assert loop.yields == (PERIOD_NS // 2 + PERIOD_NS) // YIELD_NS


def test_after_a_poll_gave_up_the_next_call_is_an_ordinary_wait(scripted):
    loop = scripted([b'a'])
    take = PeriodicTake(loop, PERIOD_NS, spin_before_ns=PERIOD_NS // 2)
    take.next(TIMEOUT_NS)
    take.next(TIMEOUT_NS)
    takes, yields = loop.takes, loop.yields
    assert take.next(TIMEOUT_NS) is None                     # late: rcl_wait again, one take, no poll
    assert loop.waits[-1] == TIMEOUT_NS and loop.takes == takes + 1 and loop.yields == yields


def test_the_callers_timeout_comes_first_when_it_is_shorter_than_the_sleep_to_the_spin(scripted):
    loop = scripted([b'a', None])
    take = PeriodicTake(loop, PERIOD_NS, spin_before_ns=100_000)
    take.next(TIMEOUT_NS)
    assert take.next(200_000) is None                        # the stale check's turn: no poll
    assert loop.waits[-1] == 200_000 and loop.takes == 2 and loop.yields == 0
