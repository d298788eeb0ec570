"""ControllerLog (the node's bag) without a ROS graph: roles, parameters YAML."""
from __future__ import annotations

import time

import numpy as np
import yaml
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.bag.controller_log import LOG_TIME_OFFSET_KEY, ROLE_KEYS, ControllerLog
from sit_controller.bag.plot import recording_from_bag
from sit_controller.bag.reader import BagReader
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.core.config import ControllerConfig
from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.models import JOINT_NAMES
from sit_controller.ros.loop import telemetry

from ros_helpers import PARAMETERS, TELEMETRY


def _ten_tick_log(path) -> BagReader:
    """A ControllerLog of the parameters (gains.rho 4.5) and ten ticks of state, command and telemetry, read back."""
    clock = iter(range(1_000_000_000, 2_000_000_000, 1_000_000))
    log = ControllerLog(path, node_name=CONTROLLER_NODE_NAME, fully_qualified_name='/' + CONTROLLER_NODE_NAME,
                        state_topic=STATE_TOPIC, command_topic=COMMAND_TOPIC,
                        qos={}, clock_ns=lambda: next(clock))
    config = ControllerConfig.from_parameters({'gains.rho': 4.5})
    assert log.parameters(config.parameters)
    for _ in range(10):
        log.state(JointState(name=['a'], position=[0.0], velocity=[0.0]))
        log.command(Float64MultiArray(data=[0.0] * len(JOINT_NAMES)))
        log.telemetry(Float64MultiArray(data=[1.0] * 4))
    log.close()
    return BagReader(path)


def test_controller_log_names_a_role_for_every_topic(tmp_path):
    reader = _ten_tick_log(tmp_path / 'log')
    assert {reader.custom_data[key] for key in ROLE_KEYS.values()} == set(reader.topics)


def test_controller_log_records_every_telemetry_message(tmp_path):
    assert _ten_tick_log(tmp_path / 'log').topics[TELEMETRY].message_count == 10


def test_controller_log_records_the_parameter_document(tmp_path):
    _, msg = next(_ten_tick_log(tmp_path / 'log').decoded([PARAMETERS]))
    document = yaml.safe_load(msg.data)
    assert document[CONTROLLER_NODE_NAME]['ros__parameters']['gains']['rho'] == 4.5


def test_sit_plot_breaks_lines_between_two_armings(tmp_path):
    """A log with two armings 80 s apart (e.g. stale, then fresh states): the Recording has a gap
    (NaN) between them, so no line joins the last tick of the first to the first of the second."""
    clock = iter(range(1_000_000_000, 9_000_000_000, 1_000_000))
    log = ControllerLog(tmp_path / 'log', node_name='sit_controller', fully_qualified_name='/sit_controller',
                        state_topic=STATE_TOPIC, command_topic=COMMAND_TOPIC,
                        qos={}, clock_ns=lambda: next(clock))
    log.parameters(ControllerConfig.from_parameters({}).parameters)
    row = np.zeros(telemetry.SIZE)
    ticks = [(10.0 + 0.001 * k, 0.001 * k, 0.0) for k in range(50)] + \
            [(90.0 + 0.001 * k, 0.001 * k, 5.0) for k in range(50)]       # (t_s, t since arming, dq_4)
    for t_s, t_since_s, dq4 in ticks:
        row[telemetry.SLICES['t_s']], row[telemetry.SLICES['t_since_arming_s']] = t_s, t_since_s
        row[telemetry.SLICES['dq'].start + 3] = dq4
        log.telemetry(row.copy())
    log.close()
    recording, source = recording_from_bag(tmp_path / 'log')
    assert source == 'recorded'
    t_s, dq4 = recording.t_s, recording['dq'][:, 3]
    gaps = np.flatnonzero(np.isnan(t_s))
    assert gaps.tolist() == [50] and np.isnan(dq4[50]) and not recording['breach'][50]
    assert np.all(np.diff(t_s[:50]) > 0) and np.all(np.diff(t_s[51:]) > 0)
    assert t_s[51] == 0.0 and abs(t_s[49] - (10.049 - 90.0)) < 1e-9      # t = 0 at the last arming
    assert np.nanmax(dq4[:50]) == 0.0 and np.nanmin(dq4[51:]) == 5.0


def _sim_time_log(path):
    """A ControllerLog under sim time (node clock from 0, 1 ms a message): five telemetry rows and one
    state logged at 7 ms; (its metadata, the reader, the wall clock (ns) before and after)."""
    sim_ns = iter(range(0, 1_000_000_000, 1_000_000))          # sim clock: 0, 1 ms, 2 ms, ...
    before_ns = time.time_ns()
    log = ControllerLog(path, node_name=CONTROLLER_NODE_NAME, fully_qualified_name='/' + CONTROLLER_NODE_NAME,
                        state_topic=STATE_TOPIC, command_topic=COMMAND_TOPIC,
                        qos={}, clock_ns=lambda: next(sim_ns), sim_time=True)
    for _ in range(5):
        log.telemetry(np.zeros(telemetry.SIZE))
    log.state(JointState(name=['a'], position=[0.0], velocity=[0.0]), log_time_ns=7_000_000)
    metadata = log.close()
    return metadata, BagReader(path), before_ns, time.time_ns()


def test_sim_time_log_is_dated_by_the_wall_clock(tmp_path):
    """Metadata starting_time and log times are today's date (not 1970), consistent with each other (ros2
    bag play starts its clock at starting_time)."""
    metadata, reader, before_ns, after_ns = _sim_time_log(tmp_path / 'log')
    start_ns = metadata['starting_time']['nanoseconds_since_epoch']
    assert before_ns <= start_ns <= after_ns and start_ns == min(m.log_time_ns for m in reader.messages())
    assert reader.metadata['starting_time']['nanoseconds_since_epoch'] == start_ns


def test_sim_time_log_keeps_the_node_timeline_in_its_offset(tmp_path):
    """Log times are spaced as the node clock, and custom_data gives the shift back to it."""
    _, reader, _, _ = _sim_time_log(tmp_path / 'log')
    offset_ns = int(reader.custom_data[LOG_TIME_OFFSET_KEY])
    assert sorted(m.log_time_ns - offset_ns for m in reader.messages()) == [
        1_000_000, 2_000_000, 3_000_000, 4_000_000, 5_000_000, 7_000_000]                # the node's (sim) times
