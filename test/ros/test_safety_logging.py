"""Logging failures never stop control: a bag path that cannot be created (even by root: a regular
file in place of a directory, a path inside /proc) and the disk filling up during the run (the
writer's OSError: ENOSPC at the writer level, EFBIG from a file-size limit on a live node) are
reported in /diagnostics (log_error) and in the log, while the commands go on."""
import errno
import os
import resource
import signal
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray

from sit_controller.bag import writer as writer_module
from sit_controller.bag.writer import BagWriter, TopicSpec
from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, StateFeeder, diagnostics_values, wait_for

MODULE = 'sit_controller.ros.controller_node'
Q_OFF = list(HOME_Q)
Q_OFF[1] += 0.005
HOLD = ['-p', 'reference.type:=hold', '-p', 'tbg.T_s:=[0.05]', '-p', 'state_timeout_s:=2.0',
        '-p', 'diagnostics_period_s:=0.1']
TOPIC = TopicSpec('/t', 'std_msgs/msg/String')


class FullDisk:
    """A binary file whose writes fail with ENOSPC once `capacity` bytes were written."""

    def __init__(self, path, capacity: int):
        self._file = open(path, 'wb')  # noqa: SIM115  (a file object: closed by its close())
        self.capacity, self.written = capacity, 0

    def write(self, data) -> int:
        if self.written + len(data) > self.capacity:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.written += len(data)
        return self._file.write(data)

    def __getattr__(self, name):
        return getattr(self._file, name)


def test_writer_on_a_full_disk_reports_every_drop_without_raising(tmp_path, monkeypatch):
    real_open = open
    monkeypatch.setattr(writer_module, 'open', lambda path, mode='r', *args, **kwargs:
                        FullDisk(path, 4096) if mode == 'wb' else real_open(path, mode, *args, **kwargs),
                        raising=False)                                 # the .mcap file only
    bag = BagWriter(tmp_path / 'full', [TOPIC], max_chunk_age_s=0.0, drain_period_s=0.01)
    for _ in range(20):                                               # incompressible: the disk fills
        assert bag.write('/t', b'\x00\x01\x00\x00' + os.urandom(2000), 1) in (True, False)   # never raises
    assert wait_for(lambda: bag.error is not None, 10.0)
    assert isinstance(bag.error, OSError) and bag.error.errno == errno.ENOSPC
    dropped = bag.dropped
    assert bag.write('/t', b'\x00\x01\x00\x00', 2) is False and bag.dropped == dropped + 1
    with pytest.raises(Exception, match='No space left'):
        bag.close()


@pytest.mark.parametrize('path', ['/proc/sit_controller_bag/run', 'FILE/bag'], ids=['proc', 'file_as_dir'])
def test_writer_unwritable_path_is_an_oserror(tmp_path, path):
    if path.startswith('FILE'):
        (tmp_path / 'file.txt').write_text('a regular file')
        path = str(tmp_path / 'file.txt' / 'bag')
    with pytest.raises(OSError):
        BagWriter(path, [TOPIC])


@pytest.mark.ros
def test_control_goes_on_with_an_unwritable_log_path_reported(ros_domain, tmp_path):
    _, start, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    (tmp_path / 'file.txt').write_text('not a directory')
    bag = tmp_path / 'file.txt' / 'bag'
    node = start(MODULE, ['--params-file', str(CONTROLLER_PARAMS), *HOLD, '-p', 'log.enabled:=true',
                          '-p', f'log.path:={bag}'], 'controller')
    feeder = StateFeeder(probe, Q_OFF)
    try:
        assert wait_for(lambda: len(commands) > 30 and abs(commands[-1].data[1]) > 0.5), node.log()
        status = lambda: diagnostics_values(diagnostics, 'sit_controller')
        assert wait_for(lambda: status().get('armed') == 'True' and status().get('log_error'))
        values = status()
        assert 'cannot open the bag' in values['log_error'] and str(bag) in values['log_error']
        assert 'NotADirectoryError' in values['log_error']
        assert values['log_enabled'] == 'False' and values['_level'] == 1 and 'logging failed' in values['_message']
        assert 'logging disabled' in node.log()
    finally:
        feeder.stop()


@pytest.mark.ros
def test_control_goes_on_with_a_disk_full_during_the_run_reported(ros_domain, tmp_path):
    """The node's bag hits a file-size limit (RLIMIT_FSIZE: write fails with EFBIG, as with a full
    disk it fails with ENOSPC) during the run: commands go on, diagnostics and log report it."""
    domain_id, _, probe = ros_domain
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    limit = 96 * 1024

    def limit_file_size():                    # Python ignores SIGXFSZ: the write raises OSError
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED='1',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4',           # no shared-memory segment files
               ROS_LOG_DIR=str(tmp_path / 'ros_log'))
    log_path = tmp_path / 'controller.log'
    with log_path.open('w') as log:
        proc = subprocess.Popen(
            [sys.executable, '-m', MODULE, '--ros-args', '--params-file', str(CONTROLLER_PARAMS), *HOLD,
             '-p', 'log.enabled:=true', '-p', f'log.path:={tmp_path / "bag"}', '--disable-external-lib-logs'],
            env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
            preexec_fn=limit_file_size)  # noqa: PLW1509  (RLIMIT_FSIZE in the child only, before exec)
    feeder = StateFeeder(probe, Q_OFF, rate_hz=500.0)
    status = lambda: diagnostics_values(diagnostics, 'sit_controller')
    try:
        assert wait_for(lambda: status().get('log_error'), 60.0), log_path.read_text()
        n = len(commands)
        ticks = int(status()['ticks'])
        assert wait_for(lambda: len(commands) > n + 100 and int(status()['ticks']) > ticks + 100)  # control goes on
        values = status()
        assert 'bag writer failed' in values['log_error'] and 'File too large' in values['log_error']
        assert values['armed'] == 'True' and values['_level'] == 1 and 'logging failed' in values['_message']
        assert int(values['log_write_failures']) == 1 and int(values['log_dropped_messages']) > 0
        assert abs(commands[-1].data[1]) > 0.5
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
        text = log_path.read_text()
        assert 'logging failed: bag writer failed' in text and 'zero torque commanded' in text
        assert 'bag not finalized' in text and 'Traceback' not in text
    finally:
        feeder.stop()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
