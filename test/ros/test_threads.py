"""Thread priorities: in a node started under chrt -f p the loop keeps SCHED_FIFO p and the
background threads go to SCHED_FIFO p - 1 (below the loop, above every SCHED_OTHER process: no
priority inversion through the GIL); without chrt they get a higher nice value."""
import os
import subprocess
import sys

import pytest

from sit_controller.ros.loop.threads import realtime_launch_prefix

PROBE = '''
import os, threading
from sit_controller.ros.loop.threads import lower_this_thread_priority
seen = {}
def background():
    seen['lowered'] = lower_this_thread_priority()
    seen['policy'] = os.sched_getscheduler(threading.get_native_id())
    seen['priority'] = os.sched_getparam(threading.get_native_id()).sched_priority
    seen['nice'] = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
thread = threading.Thread(target=background)
thread.start(); thread.join()
print(os.sched_getscheduler(0) == os.SCHED_FIFO, os.sched_getparam(0).sched_priority, seen['lowered'],
      seen['policy'] == os.SCHED_FIFO, seen['priority'], seen['nice'])
'''


def test_no_prefix_when_not_asked():
    assert realtime_launch_prefix(0) == ([], 'SCHED_OTHER (not asked)')


def test_the_background_thread_runs_one_fifo_priority_below_the_loop():
    prefix, scheduler = realtime_launch_prefix(5)
    if not prefix:
        pytest.skip(f'this user cannot use SCHED_FIFO: {scheduler}')
    assert scheduler == 'SCHED_FIFO 5 (chrt)'
    out = subprocess.run([*prefix, sys.executable, '-c', PROBE], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    loop_fifo, loop_priority, lowered, background_fifo, background_priority, _ = out.stdout.split()
    assert (loop_fifo, loop_priority, lowered, background_fifo) == ('True', '5', 'True', 'True')
    assert background_priority == '4'


def test_background_thread_without_fifo_gets_a_higher_nice_value():
    out = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    loop_fifo, _, lowered, background_fifo, _, nice = out.stdout.split()
    assert (loop_fifo, lowered, background_fifo) == ('False', 'True', 'False')
    assert int(nice) >= 10


@pytest.mark.ros
def test_run_in_thread_runs_the_call_in_the_spinning_thread(ros_domain):
    """ExecutorThread.run_in_thread (what send_goal sends its action requests through): the function runs in
    the executor's thread and its value comes back; its exception is raised in the caller; a thread that
    does not spin makes it time out."""
    import threading

    import rclpy
    from rclpy.context import Context

    from sit_controller.ros.loop.rt import ExecutorThread
    domain_id, _, _ = ros_domain
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = rclpy.create_node('run_in_thread', context=context)
        spinner = ExecutorThread(node, period_s=0.01, background=False).start()
        assert spinner.run_in_thread(threading.get_ident) == spinner.thread.ident != threading.get_ident()
        with pytest.raises(ZeroDivisionError):
            spinner.run_in_thread(lambda: 1 / 0)
        spinner.stop()
        with pytest.raises(TimeoutError, match='did not run within 0.2 s'):
            spinner.run_in_thread(threading.get_ident, timeout_s=0.2)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
