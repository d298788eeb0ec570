"""Session set-up: the core's compiled kernels are loaded (or compiled) once before any test, so that
no node started by a test compiles them on its first tick (`make` has usually done it already).
The ROS helpers' fixtures (`ros_domain`) are available to every test module. A test that starts a
ROS context or a node process in this process must be marked `ros` (`make test-fast` runs the rest):
unmarked, rclpy.init and processes.node_argv refuse."""
import pytest
import rclpy

from sit_controller.core.warmup import warm_up
from sit_controller.ros import processes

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
