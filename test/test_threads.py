"""Thread priorities: a node started under chrt -f keeps SCHED_FIFO for its loop only."""
import os
import subprocess
import sys

import pytest

from sit_controller.ros.threads import realtime_launch_prefix

PROBE = '''
import os, threading
from sit_controller.ros.threads import lower_this_thread_priority
seen = {}
def background():
    seen['lowered'] = lower_this_thread_priority()
    seen['policy'] = os.sched_getscheduler(threading.get_native_id())
    seen['nice'] = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
thread = threading.Thread(target=background)
thread.start(); thread.join()
print(os.sched_getscheduler(0) == os.SCHED_FIFO, seen['lowered'], seen['policy'] == os.SCHED_OTHER, seen['nice'])
'''


def test_no_prefix_when_not_asked():
    assert realtime_launch_prefix(0) == ([], 'SCHED_OTHER (not asked)')


def test_background_thread_leaves_the_inherited_fifo_policy_and_the_loop_keeps_it():
    prefix, scheduler = realtime_launch_prefix(5)
    if not prefix:
        pytest.skip(f'this user cannot use SCHED_FIFO: {scheduler}')
    assert scheduler == 'SCHED_FIFO 5 (chrt)'
    out = subprocess.run([*prefix, sys.executable, '-c', PROBE], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    loop_fifo, lowered, background_other, nice = out.stdout.split()
    assert (loop_fifo, lowered, background_other) == ('True', 'True', 'True')
    assert int(nice) >= 10
