"""Thread helpers without ROS imports."""
from __future__ import annotations

import os
import threading

BACKGROUND_NICE = 10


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
