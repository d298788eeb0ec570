"""Thread helpers without ROS imports."""
from __future__ import annotations

import os
import shutil
import subprocess
import threading

BACKGROUND_NICE = 10
ROBOT_PC_FIFO_PRIORITY = 10    # sit-bench and make soak start both nodes under SCHED_FIFO 10 where permitted


def lower_this_thread_priority(nice: int = BACKGROUND_NICE) -> bool:
    """Give the calling thread a higher nice value (Linux threads have their own; unprivileged), so
    that on a busy machine the OS runs the 1 kHz loop thread before this background one (bag writer,
    parameter/diagnostics executor). A thread that inherited a real-time policy (the process started
    under `chrt -f`) first returns to SCHED_OTHER: only the loop keeps the real-time priority.
    Returns False where the OS refuses or does not support it."""
    tid = threading.get_native_id()
    try:
        if os.sched_getscheduler(tid) != os.SCHED_OTHER:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        os.setpriority(os.PRIO_PROCESS, tid, nice)
    except (OSError, AttributeError):
        return False
    return True


def realtime_launch_prefix(priority: int) -> tuple[list[str], str]:
    """The command prefix that starts a node under SCHED_FIFO `priority` (`chrt -f`, as on a robot
    PC), and what it gives: (['chrt', '-f', p], 'SCHED_FIFO p (chrt)') where this user may (root,
    CAP_SYS_NICE or an rtprio limit), else ([], 'SCHED_OTHER (why)'). priority 0: no prefix.
    Every thread of such a process inherits the policy; the background threads drop it again
    (lower_this_thread_priority), so the 1 kHz loop and the middleware's threads keep it."""
    if priority <= 0:
        return [], 'SCHED_OTHER (not asked)'
    chrt = shutil.which('chrt')
    if chrt is None:
        return [], 'SCHED_OTHER (no chrt on PATH)'
    trial = subprocess.run([chrt, '-f', str(priority), 'true'], capture_output=True, text=True, check=False)
    if trial.returncode != 0:
        return [], f'SCHED_OTHER (chrt -f {priority} refused: {trial.stderr.strip()[:120]})'
    return [chrt, '-f', str(priority)], f'SCHED_FIFO {priority} (chrt)'
