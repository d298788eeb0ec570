"""Session set-up: the core's compiled kernels are loaded (or compiled) once before any test, so that
no node started by a test compiles them on its first tick (`make` has usually done it already).
The ROS helpers' fixtures (`ros_domain`) are available to every test module. A test that starts a
ROS context or a node process in this process must be marked `ros` (`make test-fast` runs the rest):
unmarked, rclpy.init and processes.node_argv refuse.

Every participant of the session (this process's and every node it starts, their children too) runs
Fast DDS on UDP over the loopback interface only, with unicast discovery to 127.0.0.1
(test/fastdds_udp_loopback.xml says why: not shared memory, which crashed after SIGKILLed peers).
"""
import os
from pathlib import Path

import pytest
import rclpy

from sit_controller import processes
from sit_controller.core.warmup import warm_up

os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(Path(__file__).with_name('fastdds_udp_loopback.xml'))
os.environ.pop('FASTDDS_DEFAULT_PROFILES_FILE', None)
os.environ[processes.DISCOVERY_ENV] = 'SUBNET'      # the profile's transports apply (processes module)
pytest_plugins = ('ros_helpers',)


def pytest_sessionstart(session):
    warm_up()


@pytest.fixture(autouse=True)
def _ros_only_in_ros_tests(request, monkeypatch):
    if request.node.get_closest_marker('ros') is not None:
        return

    def refuse(*args, **kwargs):
        raise RuntimeError(f'{request.node.nodeid} starts ROS but is not marked @pytest.mark.ros')
    monkeypatch.setattr(rclpy, 'init', refuse)
    monkeypatch.setattr(processes, 'node_argv', refuse)
