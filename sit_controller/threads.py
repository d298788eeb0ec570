"""Thread helpers without ROS imports."""
from __future__ import annotations

import os
import threading

BACKGROUND_NICE = 10


def lower_this_thread_priority(nice: int = BACKGROUND_NICE) -> bool:
    """Give the calling thread a higher nice value (Linux threads have their own; unprivileged), so
    that on a busy machine the OS runs the 1 kHz loop thread before this background one (bag writer,
    parameter/diagnostics executor). Returns False where the OS refuses or does not support it."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), nice)
    except (OSError, AttributeError):
        return False
    return True
