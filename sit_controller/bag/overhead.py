"""Logging overhead on the controller's path, for the benchmark suite (sit-bench): per tick the node
hands ControllerLog the state, the command and the telemetry (serialize + enqueue each)."""
from __future__ import annotations

import tempfile
import time

import numpy as np
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.bag.controller_log import ControllerLog


def measure_logging_overhead(n_ticks: int = 5000, period_s: float = 0.001) -> dict:
    """Time the three log calls of n_ticks ticks paced at period_s (the writer thread runs as in the
    node); returns median, p99 and max in microseconds and the messages dropped."""
    state = JointState(name=[f'fr3_joint{i}' for i in range(1, 8)], position=[0.1] * 7, velocity=[0.0] * 7,
                       effort=[0.0] * 7)
    command = Float64MultiArray(data=[0.5] * 7)
    telemetry = Float64MultiArray(data=[0.25] * 88)
    costs_s = np.empty(n_ticks)
    with tempfile.TemporaryDirectory() as tmp:
        log = ControllerLog(f'{tmp}/overhead', node_name='sit_controller', fully_qualified_name='/sit_controller',
                            state_topic='/franka/joint_states', command_topic='/effort_controller/commands',
                            qos={}, clock_ns=time.time_ns)
        next_tick = time.perf_counter()
        for k in range(n_ticks):
            state.header.stamp.sec, state.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
            started = time.perf_counter()
            log.state(state)
            log.command(command)
            log.telemetry(telemetry)
            costs_s[k] = time.perf_counter() - started
            next_tick += period_s
            time.sleep(max(next_tick - time.perf_counter(), 0.0))
        metadata = log.close()
    us = costs_s * 1e6
    return {'ticks': n_ticks, 'median_us': float(np.median(us)), 'p99_us': float(np.percentile(us, 99)),
            'max_us': float(us.max()), 'dropped': log.dropped, 'messages_written': metadata['message_count']}
