"""ros.diagnostics' reader over a live graph: what a node builds (status, array) is what DiagnosticsWatch
keeps, each node's latest by its name, its level as an int (the runner, the soak and the tests read it)."""
import pytest
from diagnostic_msgs.msg import DiagnosticArray

from sit_controller.contract.health import Level
from sit_controller.contract.topics import DIAGNOSTICS_TOPIC
from sit_controller.ros import diagnostics

from ros_helpers import wait_for

pytestmark = pytest.mark.ros          # an rclpy context in this process (make test-fast skips)


def report(name: str, level: Level, steps: int) -> DiagnosticArray:
    """One node's array as the nodes build it."""
    status = diagnostics.status(f'{name}: simulated FR3', 'mujoco_fr3', level, 'running', {'steps': steps})
    return diagnostics.array(status, DiagnosticArray().header.stamp)


def test_the_watch_keeps_each_nodes_latest_values(ros_domain):
    _, _, probe = ros_domain
    watch = diagnostics.DiagnosticsWatch(probe.node)
    publisher = probe.publisher(DiagnosticArray, DIAGNOSTICS_TOPIC)
    assert wait_for(lambda: publisher.get_subscription_count() >= 1)
    for steps in (3, 4):
        publisher.publish(report('sim_bridge', Level.WARN, steps))
    publisher.publish(report('command_guard', Level.OK, 0))
    assert wait_for(lambda: watch.values('command_guard'))
    assert watch.values('sim_bridge') == {'steps': '4', '_level': 1, '_message': 'running'}
    assert set(watch.latest) == {'sim_bridge', 'command_guard'}


def test_a_node_not_heard_from_has_no_values(ros_domain):
    assert diagnostics.DiagnosticsWatch(ros_domain[2].node).values('sim_bridge') == {}


@pytest.mark.parametrize('level', list(Level))
def test_a_status_reads_back_as_built(level):
    built = report('sit_controller', level, 7).status[0]
    assert diagnostics.node_of(built) == 'sit_controller'
    assert diagnostics.status_values(built) == {'steps': '7', '_level': int.from_bytes(diagnostics.LEVELS[level],
                                                                                        'little'),
                                                '_message': 'running'}
