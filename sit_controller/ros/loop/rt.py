"""Building blocks of the dedicated 1 kHz loops (controller fast path, bridge), on rclpy's API.

Why not the executor: rclpy's SingleThreadedExecutor rebuilds a wait set over every entity of the
node (parameter services, timers, ...) and deserializes into Python message objects on each
wake-up; measured here, that is most of the ~2.4 ms round trip of a stock ping-pong. A dedicated
loop waits on ONE subscription (plus a guard condition to stop it), takes the serialized bytes and
decodes them itself (sit_controller.ros.loop.cdr). Everything else of the node (parameter services,
~/rearm, diagnostics, /clock of use_sim_time) stays on a regular SingleThreadedExecutor spun in
a second thread: it sleeps in rcl_wait (GIL released) and wakes only for that slow traffic.

    DedicatedGroup   callback group that no executor may execute: its subscription belongs to the loop
    RawSubscriptionWaiter   wait set (1 subscription + 1 guard condition) -> take serialized bytes
    PeriodicTake     the next message of a periodic stream: rcl_wait, optionally a poll before it is due
    ExecutorThread   the node's other entities, spun in a daemon thread; run_in_thread, send_goal (an
                     action goal's requests sent from that thread: rclpy's ActionClient is not thread-safe)
    tune_process     gc.freeze + higher thresholds, timer slack, CPU affinity, SCHED_FIFO if allowed
    SampleRing       preallocated int64 samples (latencies, periods) for the benchmark

The nodes' main() (init, refusals, SIGINT/SIGTERM) is ros.node_main.run_node.

The wait set is rclpy's own `_rclpy.WaitSet`, used the way rclpy's public `wait_for_message` uses it.
"""
from __future__ import annotations

import ctypes
import gc
import os
import sys
import threading
import time

import numpy as np
from rclpy.callback_groups import CallbackGroup
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from sit_controller.ros.loop.threads import lower_this_thread_priority


class DedicatedGroup(CallbackGroup):
    """A callback group no executor executes: executors leave its entities out of their wait sets,
    so a subscription in it is taken only by its own dedicated loop."""

    def can_execute(self, entity) -> bool:
        """Never: no executor takes its entities."""
        return False

    def beginning_execution(self, entity) -> bool:
        """Never: no executor starts its callbacks."""
        return False

    def ending_execution(self, entity) -> None:
        """Nothing to release: nothing began."""


class RawSubscriptionWaiter:
    """Waits on one raw subscription and a stop guard condition; `wait(timeout_ns)` then `take()`."""

    def __init__(self, subscription, context):
        if not subscription.raw:
            raise ValueError('RawSubscriptionWaiter needs a subscription created with raw=True')
        self.subscription = subscription
        self._handle = subscription.handle
        self._msg_type = subscription.msg_type
        self.guard = GuardCondition(None, None, context=context)
        self._wait_set = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, context.handle)
        self._guard_handle = self.guard.handle

    def wait(self, timeout_ns: int) -> None:
        """Block (GIL released) until a message or the guard is ready, or timeout_ns (-1: forever)."""
        ws = self._wait_set
        ws.clear_entities()
        ws.add_subscription(self._handle)
        ws.add_guard_condition(self._guard_handle)
        ws.wait(timeout_ns)

    def take(self) -> bytes | None:
        """The next serialized message, or None."""
        taken = self._handle.take_message(self._msg_type, True)
        return None if taken is None else taken[0]

    def wake(self) -> None:
        """Make a blocked wait() return (thread-safe; e.g. on stop)."""
        self.guard.trigger()


class PeriodicTake:
    """The next message of a stream that comes every period_ns (the robot's 1 kHz states).

    spin_before_ns 0: sleep in rcl_wait (GIL released) until it comes. Otherwise sleep until
    spin_before_ns before it is due (period_ns after the last one was taken), then poll for it
    (take, sched_yield, take, ...: the thread keeps its CPU awake instead of being woken from an
    idle vCPU when it comes), for at most one more period; a message that late is waited for in
    rcl_wait again. The poll costs up to spin_before_ns of CPU per period (docs/realtime.md).
    """

    def __init__(self, waiter: RawSubscriptionWaiter, period_ns: int, spin_before_ns: int = 0):
        self.waiter, self.period_ns, self.spin_before_ns = waiter, int(period_ns), int(spin_before_ns)
        self._due_ns: int | None = None

    def next(self, timeout_ns: int) -> bytes | None:
        """The next message, or None after at most timeout_ns (earlier when a poll gave up)."""
        waiter, due_ns = self.waiter, self._due_ns
        if not self.spin_before_ns or due_ns is None:
            waiter.wait(timeout_ns)
            return self._taken(waiter.take())
        sleep_ns = due_ns - self.spin_before_ns - time.monotonic_ns()
        if sleep_ns > 0:
            waiter.wait(min(sleep_ns, timeout_ns))
            raw = waiter.take()
            if raw is not None or sleep_ns > timeout_ns:        # early, or the caller's timeout first
                return self._taken(raw)
        give_up_ns = due_ns + self.period_ns
        raw = waiter.take()
        while raw is None and time.monotonic_ns() < give_up_ns:
            os.sched_yield()          # a same-priority SCHED_FIFO thread (the middleware's) may run
            raw = waiter.take()
        if raw is None:
            self._due_ns = None       # late: wait for it in rcl_wait
        return self._taken(raw)

    def _taken(self, raw: bytes | None) -> bytes | None:
        if raw is not None:
            self._due_ns = time.monotonic_ns() + self.period_ns
        return raw


class ExecutorThread:
    """A SingleThreadedExecutor spinning `node` in a daemon thread until `stop()`; a `background`
    thread (the nodes' slow traffic) runs at lower priority than the 1 kHz loop."""

    def __init__(self, node, period_s: float = 0.1, background: bool = True):
        from rclpy.executors import SingleThreadedExecutor
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self._node = node
        self._stop = threading.Event()
        self._period_s = period_s
        self._background = background
        self.thread = threading.Thread(target=self._spin, name=f'{node.get_name()}-executor', daemon=True)

    def start(self) -> ExecutorThread:
        """Start the spinning thread; returns self."""
        self.thread.start()
        return self

    def _spin(self) -> None:
        if self._background:
            lower_this_thread_priority()     # parameters, services, diagnostics: not the 1 kHz path
        while not self._stop.is_set() and self._node.context.ok():
            self.executor.spin_once(timeout_sec=self._period_s)

    def stop(self) -> None:
        """Stop spinning, join the thread (at most 2 s) and remove the node from the executor."""
        self._stop.set()
        self.executor.wake()
        self.thread.join(2.0)
        self.executor.remove_node(self._node)

    def run_in_thread(self, function, *args, timeout_s: float = 10.0):
        """function(*args) called in the spinning thread; its return value (TimeoutError after timeout_s).

        For rclpy's ActionClient, which registers a request after sending it without a lock: a response
        that the spinning thread takes in between is dropped ('Ignoring unexpected result response'),
        which a loaded machine makes happen. Its exception is raised here (rclpy would raise it in the
        spinning thread and end it)."""
        def call():
            try:
                return function(*args), None
            except Exception as err:              # noqa: BLE001 (handed to the caller)
                return None, err

        task = self.executor.create_task(call)
        self.executor.wake()
        if not _wait_done(task, time.monotonic() + timeout_s):
            raise TimeoutError(f'{getattr(function, "__name__", function)} did not run within {timeout_s:g} s')
        value, error = task.result()
        if error is not None:
            raise error
        return value

    def send_goal(self, client, goal, timeout_s: float = 20.0) -> int | None:
        """One goal through the action client of this thread's node (what `ros2 action send_goal` does),
        its goal and result requests sent from the spinning thread; the final GoalStatus status, or None if
        the server is not there, refuses the goal or does not answer, each within timeout_s."""
        deadline = time.monotonic() + timeout_s
        if not client.wait_for_server(timeout_sec=timeout_s):
            return None
        sent = self.run_in_thread(client.send_goal_async, goal, timeout_s=timeout_s)
        if not _wait_done(sent, deadline) or not sent.result().accepted:
            return None
        result = self.run_in_thread(sent.result().get_result_async, timeout_s=timeout_s)
        return result.result().status if _wait_done(result, deadline) else None


def _wait_done(future, deadline_s: float) -> bool:
    """Poll an rclpy Future (done in the spinning thread) until it is done or time.monotonic() passes deadline_s."""
    while not future.done() and time.monotonic() < deadline_s:
        time.sleep(0.005)
    return future.done()


_PR_SET_TIMERSLACK = 29


SWITCH_INTERVAL_S = 1e-4


def tune_process() -> dict:
    """Unprivileged real-time hints, after start-up; returns what was applied and what the loop
    thread runs with (for the results and diagnostics).

    - gc: collect, freeze the start-up objects (never scanned again), raise the gen-0 threshold
      so that the (allocation-poor) loop triggers a collection rarely; the loop allocates only
      short-lived, acyclic objects that reference counting frees at once.
    - GIL switch interval SWITCH_INTERVAL_S (default 5 ms): a thread woken in rcl_wait (the 1 kHz
      loop) waits at most that long for the GIL held by another thread (the executor, the bag
      writer), instead of up to 5 ms.
    - timer slack 1 us (prctl PR_SET_TIMERSLACK; default 50 us): sleeps wake on time.
    - reported, not set: the scheduling policy and CPUs, which come from how the process was
      started (`chrt -f`, `taskset`; docs/realtime.md).
    """
    report = {}
    gc.collect()
    gc.freeze()
    gc.set_threshold(100_000, 50, 100)
    report['gc'] = 'frozen, threshold 100000'
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    report['switch_interval_s'] = SWITCH_INTERVAL_S
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        report['timer_slack_ns'] = 1000 if libc.prctl(_PR_SET_TIMERSLACK, 1000, 0, 0, 0) == 0 else 'refused'
    except OSError as err:      # not Linux
        report['timer_slack_ns'] = f'unavailable ({err})'
    try:
        fifo = os.sched_getscheduler(0) == os.SCHED_FIFO
        report['scheduler'] = f'SCHED_FIFO {os.sched_getparam(0).sched_priority}' if fifo else 'SCHED_OTHER'
        report['cpu_affinity'] = sorted(os.sched_getaffinity(0))
    except (OSError, AttributeError) as err:     # not Linux
        report['scheduler'] = f'unknown ({err})'
    return report


class SampleRing:
    """Preallocated ring of int64 samples (ns); `values()` gives the kept ones in order."""

    def __init__(self, capacity: int = 200_000):
        # written now, so the pages are resident from the start: np.zeros' calloc would map them
        # lazily, and the ring would show as ~1.6 MB of memory growth over its first 200 s
        self.samples = np.empty(capacity, dtype=np.int64)
        self.samples.fill(0)
        self.count = 0

    def add(self, value: int) -> None:
        """Keep one sample, overwriting the oldest once the ring is full."""
        self.samples[self.count % self.samples.size] = value
        self.count += 1

    def values(self) -> np.ndarray:
        """The kept samples, oldest first (a copy)."""
        n, cap = self.count, self.samples.size
        if n <= cap:
            return self.samples[:n].copy()
        start = n % cap
        return np.concatenate([self.samples[start:], self.samples[:start]])

    def clear(self) -> None:
        """Forget every sample."""
        self.count = 0
