"""Logging overhead on the controller's path, for the benchmark suite (sit-bench): per tick the node
hands ControllerLog the state, the command and the telemetry. On the fast path all three are the
serialized bytes the node received or published anyway (enqueue only); on the stock path the
command and telemetry are numpy arrays written into preallocated CDR buffers (sit_controller.ros.loop.cdr)."""
from __future__ import annotations

import tempfile
import time

import numpy as np
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from sit_controller.bag.controller_log import ControllerLog
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.models import JOINT_NAMES
from sit_controller.ros.loop import cdr, telemetry


def measure_logging_overhead(n_ticks: int = 5000, period_s: float = 0.001) -> dict:
    """Time the three log calls of n_ticks ticks paced at period_s (the writer thread runs as in the
    node); returns median, p99 and max in microseconds (fast path: bytes), the median of the
    stock path's calls (arrays), and the messages dropped."""
    state = JointState(name=list(JOINT_NAMES), position=[0.1] * len(JOINT_NAMES),
                       velocity=[0.0] * len(JOINT_NAMES), effort=[0.0] * len(JOINT_NAMES))
    command = cdr.Float64ArrayEncoder(len(JOINT_NAMES))
    tele = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())
    u, vector = np.full(len(JOINT_NAMES), 0.5), np.full(telemetry.SIZE, 0.25)
    costs_s = np.empty(n_ticks)
    stock_s = np.empty(n_ticks)
    with tempfile.TemporaryDirectory() as tmp:
        log, stock_log = (ControllerLog(f'{tmp}/{name}', node_name='sit_controller',
                                        fully_qualified_name='/sit_controller', state_topic=STATE_TOPIC,
                                        command_topic=COMMAND_TOPIC, qos={}, clock_ns=time.time_ns)
                          for name in ('overhead', 'overhead_stock'))
        next_tick = time.perf_counter()
        for k in range(n_ticks):
            state.header.stamp.sec, state.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
            raw_state = bytes(serialize_message(state))                 # as taken from the subscription
            raw_command, raw_tele = command.to_bytes(), tele.to_bytes()  # as published
            started = time.perf_counter()
            log.state(raw_state)
            log.command(raw_command)
            log.telemetry(raw_tele)
            middle = time.perf_counter()
            stock_log.command(u)
            stock_log.telemetry(vector)
            stock_s[k] = time.perf_counter() - middle
            costs_s[k] = middle - started
            next_tick += period_s
            time.sleep(max(next_tick - time.perf_counter(), 0.0))
        metadata = log.close()
        stock_log.close()
    us = costs_s * 1e6
    return {'ticks': n_ticks, 'median_us': float(np.median(us)), 'p99_us': float(np.percentile(us, 99)),
            'max_us': float(us.max()), 'stock_arrays_median_us': float(np.median(stock_s * 1e6)),
            'dropped': log.dropped, 'messages_written': metadata['message_count']}
