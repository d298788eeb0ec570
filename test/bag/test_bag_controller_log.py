"""ControllerLog (the node's bag) without a ROS graph: roles, parameters YAML, overhead figure."""
from __future__ import annotations

import yaml
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.bag.controller_log import ROLE_KEYS, ControllerLog
from sit_controller.bag.overhead import measure_logging_overhead
from sit_controller.bag.reader import BagReader
from sit_controller.core.config import ControllerConfig


def test_controller_log_topics_roles_and_parameters(tmp_path):
    clock = iter(range(1_000_000_000, 2_000_000_000, 1_000_000))
    log = ControllerLog(tmp_path / 'log', node_name='sit_controller', fully_qualified_name='/sit_controller',
                        state_topic='/franka/joint_states', command_topic='/effort_controller/commands',
                        qos={}, clock_ns=lambda: next(clock))
    config = ControllerConfig.from_parameters({'gains.rho': 2.5})
    assert log.parameters(config.parameters)
    for _ in range(10):
        log.state(JointState(name=['a'], position=[0.0], velocity=[0.0]))
        log.command(Float64MultiArray(data=[0.0] * 7))
        log.telemetry(Float64MultiArray(data=[1.0] * 4))
    log.close()
    reader = BagReader(tmp_path / 'log')
    assert {reader.custom_data[key] for key in ROLE_KEYS.values()} == set(reader.topics)
    assert reader.topics['/sit_controller/telemetry'].message_count == 10
    _, msg = next(reader.decoded(['/sit_controller/parameters']))
    document = yaml.safe_load(msg.data)
    assert document['sit_controller']['ros__parameters']['gains']['rho'] == 2.5


def test_measure_logging_overhead_reports_figures():
    figures = measure_logging_overhead(200)
    assert figures['dropped'] == 0 and figures['messages_written'] == 600
    assert 0.0 < figures['median_us'] <= figures['p99_us'] <= figures['max_us']
