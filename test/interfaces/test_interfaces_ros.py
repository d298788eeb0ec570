"""Our built franka_msgs / controller_manager_msgs work end to end: a node in another process, started
with no ROS environment at all (no AMENT_PREFIX_PATH, LD_LIBRARY_PATH or PYTHONPATH), serves the
recovery action and the controller-manager services under franka_ros2's names; this process calls
them, and the type hashes announced on the graph are upstream's."""
import os
import sys
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from controller_manager_msgs.srv import ListControllers, SwitchController
from franka_msgs.action import ErrorRecovery
from rclpy.action import ActionClient
from test_type_hashes import UPSTREAM, type_hashes_of_definitions

from sit_controller import processes

from ros_helpers import Probe, next_domain_id, wait_for

SERVER = Path(__file__).with_name('interface_server.py')
pytestmark = pytest.mark.ros


@pytest.fixture
def served(tmp_path):
    """(probe, server process) on a fresh domain; the server's environment: PATH, HOME and the
    session's DDS settings only."""
    domain_id = next_domain_id()
    session = {key: os.environ[key] for key in ('FASTRTPS_DEFAULT_PROFILES_FILE', processes.DISCOVERY_ENV)}
    env = processes.ros_environment(domain_id, {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path), **session})
    server = processes.NodeProcess('interface_server', [sys.executable, str(SERVER)], env,
                                   tmp_path / 'interface_server.log')
    probe = Probe(domain_id)
    try:
        yield probe, server
    finally:
        server.kill()
        probe.close()


def test_error_recovery_action_succeeds_across_processes(served):
    probe, server = served
    client = ActionClient(probe.node, ErrorRecovery, '/action_server/error_recovery')
    assert client.wait_for_server(timeout_sec=30.0), f'no action server: {server.tail()}'
    assert probe.spinner.send_goal(client, ErrorRecovery.Goal(), 30.0) == GoalStatus.STATUS_SUCCEEDED


def test_list_controllers_reports_a_switch_controller_deactivation(served):
    probe, _ = served
    listed = probe.call(ListControllers, '/controller_manager/list_controllers', ListControllers.Request(), 30.0)
    assert [(c.name, c.state, c.type) for c in listed.controller] == [
        ('effort_controller', 'active', 'effort_controllers/JointGroupEffortController')]
    request = SwitchController.Request(deactivate_controllers=['effort_controller'],
                                       strictness=SwitchController.Request.STRICT)
    request.timeout.sec = 1
    response = probe.call(SwitchController, '/controller_manager/switch_controller', request, 30.0)
    assert response.ok, response.message
    listed = probe.call(ListControllers, '/controller_manager/list_controllers', ListControllers.Request(), 30.0)
    assert [c.state for c in listed.controller] == ['inactive']
    refused = probe.call(SwitchController, '/controller_manager/switch_controller',
                         SwitchController.Request(activate_controllers=['no_such_controller']), 30.0)
    assert not refused.ok and 'no_such_controller' in refused.message


def test_the_graph_announces_upstream_type_hashes(served, tmp_path):
    """A peer built from upstream's definitions (the robot's controller manager, franka_ros2's action
    server) matches ours: the hashes the server's endpoints announce are those of upstream's text."""
    probe, _ = served
    upstream = {**type_hashes_of_definitions('controller_manager_msgs', UPSTREAM / 'controller_manager_msgs',
                                             tmp_path / 'cm'),
                **type_hashes_of_definitions('franka_msgs', UPSTREAM / 'franka_msgs', tmp_path / 'franka')}
    endpoints = {
        'rr/controller_manager/switch_controllerReply': 'controller_manager_msgs/srv/SwitchController_Response',
        'rr/controller_manager/list_controllersReply': 'controller_manager_msgs/srv/ListControllers_Response',
        'rr/action_server/error_recovery/_action/send_goalReply': 'franka_msgs/action/ErrorRecovery_SendGoal_Response',
        'rt/action_server/error_recovery/_action/feedback': 'franka_msgs/action/ErrorRecovery_FeedbackMessage',
    }

    def announced(topic):
        return [str(info.topic_type_hash) for info in probe.node.get_publishers_info_by_topic(topic, no_mangle=True)]
    assert wait_for(lambda: all(announced(topic) for topic in endpoints), 30.0), 'server endpoints not discovered'
    for topic, type_name in endpoints.items():
        assert announced(topic) == [upstream[type_name]], topic
