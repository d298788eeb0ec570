"""Thread helpers without ROS imports."""
from __future__ import annotations

import os
import shutil
import subprocess
import threading

BACKGROUND_NICE = 10
ROBOT_PC_FIFO_PRIORITY = 10    # sit-bench and make soak start both nodes under SCHED_FIFO 10 where permitted


def lower_this_thread_priority(nice: int = BACKGROUND_NICE) -> bool:
    """Put the calling background thread (bag writer, parameter/diagnostics executor) below the
    1 kHz loop thread (Linux threads have their own policy and nice value; unprivileged):

    - the process runs under SCHED_FIFO p (started with `chrt -f`): the thread goes to SCHED_FIFO
      p - 1 (at least 1). The loop preempts it, and no SCHED_OTHER process can: the thread shares
      the GIL with the loop, and a background thread preempted by a CPU-bound process while it held
      the GIL kept the loop waiting for the GIL until the scheduler ran it again (a priority
      inversion through the GIL: at SCHED_OTHER nice 10 beside a loaded machine, the pair's p99
      latency was 1.5-8 ms and 2-12 % of the ticks were missed; at FIFO p - 1, 0.6-0.8 ms, 0.5-1 %);
    - otherwise (SCHED_OTHER): nice `nice` (the loop is not real-time there either).

    Returns False where the OS refuses or does not support it."""
    tid = threading.get_native_id()
    try:
        if os.sched_getscheduler(tid) == os.SCHED_FIFO:
            priority = os.sched_getparam(tid).sched_priority
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(max(priority - 1, 1)))
        else:
            os.setpriority(os.PRIO_PROCESS, tid, nice)
    except (OSError, AttributeError):
        return False
    return True


def realtime_launch_prefix(priority: int) -> tuple[list[str], str]:
    """The command prefix that starts a node under SCHED_FIFO `priority` (`chrt -f`, as on a robot
    PC), and what it gives: (['chrt', '-f', p], 'SCHED_FIFO p (chrt)') where this user may (root,
    CAP_SYS_NICE or an rtprio limit), else ([], 'SCHED_OTHER (why)'). priority 0: no prefix.
    Every thread of such a process inherits the policy; the background threads go one priority
    below it (lower_this_thread_priority), so the 1 kHz loop and the middleware's threads come first."""
    if priority <= 0:
        return [], 'SCHED_OTHER (not asked)'
    chrt = shutil.which('chrt')
    if chrt is None:
        return [], 'SCHED_OTHER (no chrt on PATH)'
    trial = subprocess.run([chrt, '-f', str(priority), 'true'], capture_output=True, text=True, check=False)
    if trial.returncode != 0:
        return [], f'SCHED_OTHER (chrt -f {priority} refused: {trial.stderr.strip()[:120]})'
    return [chrt, '-f', str(priority)], f'SCHED_FIFO {priority} (chrt)'
