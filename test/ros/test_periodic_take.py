"""rt.PeriodicTake, the fast loop's wait, on a scripted waiter (no ROS): without a spin it sleeps in
wait() for the caller's timeout; with one it sleeps until spin_before_ns before the next message is
due, then polls take() for it, gives up a period after it was due and sleeps again. Counted, not
timed: what is asserted is which calls were made, never how long they took."""
import time

from sit_controller.ros.rt import PeriodicTake

PERIOD_NS = 2_000_000


class ScriptedWaiter:
    """take() returns the next item of `script` (None: nothing there); wait() records its timeout and
    sleeps it (bounded), as rcl_wait would with nothing to wake it."""

    def __init__(self, script):
        self.script = list(script)
        self.waits: list[int] = []
        self.takes = 0

    def wait(self, timeout_ns: int) -> None:
        self.waits.append(timeout_ns)
        time.sleep(min(max(timeout_ns, 0), 5_000_000) * 1e-9)

    def take(self):
        self.takes += 1
        return self.script.pop(0) if self.script else None


def test_without_a_spin_it_waits_for_the_callers_timeout_then_takes():
    waiter = ScriptedWaiter([b'a', None, b'b'])
    take = PeriodicTake(waiter, PERIOD_NS, 0)
    assert [take.next(10_000_000) for _ in range(3)] == [b'a', None, b'b']
    assert waiter.waits == [10_000_000] * 3 and waiter.takes == 3


def test_with_a_spin_it_sleeps_until_shortly_before_due_then_polls_until_the_message():
    # after the first message: the wait sleeps less than a period, then take() is polled: two misses, then b
    waiter = ScriptedWaiter([b'a', None, None, None, b'b'])
    take = PeriodicTake(waiter, PERIOD_NS, spin_before_ns=500_000)
    assert take.next(10_000_000) == b'a'                     # nothing due yet: an ordinary wait
    assert take.next(10_000_000) == b'b'
    assert waiter.waits[0] == 10_000_000 and len(waiter.waits) == 2
    assert 0 < waiter.waits[1] <= PERIOD_NS - 500_000       # slept until the spin started, not the timeout
    assert waiter.takes == 5                                 # then polled: no further wait


def test_a_message_later_than_a_period_after_due_ends_the_poll_and_the_next_call_sleeps():
    waiter = ScriptedWaiter([b'a'])                          # then nothing, ever
    take = PeriodicTake(waiter, PERIOD_NS, spin_before_ns=PERIOD_NS // 2)
    assert take.next(10_000_000) == b'a'
    assert take.next(10_000_000) is None                     # polled until a period after due, gave up
    polls = waiter.takes
    assert polls > 3
    assert take.next(10_000_000) is None                     # late: an ordinary wait again, one take
    assert waiter.waits[-1] == 10_000_000 and waiter.takes == polls + 1


def test_the_callers_timeout_comes_first_when_it_is_shorter_than_the_sleep_to_the_spin():
    waiter = ScriptedWaiter([b'a', None])
    take = PeriodicTake(waiter, PERIOD_NS, spin_before_ns=100_000)
    take.next(10_000_000)
    assert take.next(200_000) is None                        # the stale check's turn: no poll
    assert waiter.waits[-1] == 200_000 and waiter.takes == 2
