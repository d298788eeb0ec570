"""ros.robot_stop.controller_stop's rules on a scripted controller manager (no ROS context: the client is a
stand-in whose answers the test gives): one switch at a time, and a stop asked while a start is pending is sent once
that start is answered, never dropped; a clean shutdown leaves a robot the node stopped as it is."""
from collections import Counter

from controller_manager_msgs.srv import SwitchController
from rclpy.task import Future

from sit_controller.ros.robot_stop.controller_stop import RobotStop


class ScriptedClient:
    """switch_controller as the test answers it: every request kept with its future."""

    def __init__(self):
        self.sent: list[tuple[SwitchController.Request, Future]] = []

    def service_is_ready(self) -> bool:
        return True

    def call_async(self, request) -> Future:
        future = Future()
        self.sent.append((request, future))
        return future

    def remove_pending_request(self, future) -> None:
        pass

    def answer(self, ok: bool = True) -> None:
        self.sent[-1][1].set_result(SwitchController.Response(ok=ok))


class Lines:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def info(self, message):
        self.lines.append(('info', message))

    def warning(self, message):
        self.lines.append(('warning', message))

    def error(self, message):
        self.lines.append(('error', message))


class ScriptedNode:
    def __init__(self):
        self.client, self.logger = ScriptedClient(), Lines()

    def create_client(self, service_type, name):
        return self.client

    def get_logger(self):
        return self.logger


def robot_stop():
    """A RobotStop on a scripted node: (it, the node, its counters, the on_started calls)."""
    node, counts, started = ScriptedNode(), Counter(), []
    stop = RobotStop(node, '/controller_manager', 'effort_controller', 10.0, counts, lambda: started.append(True),
                     lambda callback: callback)
    return stop, node, counts, started


def test_a_stop_asked_while_a_start_is_pending_is_sent_when_the_start_is_answered():
    stop, node, counts, started = robot_stop()
    client = node.client
    stop.start()                                   # ~/rearm: the forwarder activated
    stop.stop()                                    # a fault before the manager answered
    assert len(client.sent) == 1 and stop.stop_queued
    assert client.sent[0][0].strictness == SwitchController.Request.STRICT    # an active forwarder refuses
    client.answer()                                # the start's answer: the robot runs ...
    assert started == [True] and counts['robot_starts'] == 1
    request, _ = client.sent[-1]                   # ... and the queued stop goes out at once
    assert len(client.sent) == 2 and list(request.deactivate_controllers) == ['effort_controller']
    assert request.strictness == SwitchController.Request.BEST_EFFORT   # already inactive is stopped too
    assert not stop.stop_queued and stop.pending
    client.answer()
    assert stop.held and counts['robot_stops'] == 1 and not stop.pending


def test_a_queued_stop_is_sent_after_a_start_that_failed_too():
    stop, node, _, _ = robot_stop()
    client = node.client
    stop.start()
    stop.stop()
    client.answer(ok=False)
    assert len(client.sent) == 2 and list(client.sent[-1][0].deactivate_controllers) == ['effort_controller']


def test_shutdown_leaves_a_robot_the_node_stopped_held_without_a_second_switch():
    stop, node, _, _ = robot_stop()
    client = node.client
    stop.stop()
    client.answer()
    stop.stop_at_shutdown(lambda timeout_s: None)
    assert len(client.sent) == 1 and stop.held


def test_shutdown_stops_a_robot_the_node_started():
    stop, node, counts, _ = robot_stop()
    client = node.client
    stop.stop()
    client.answer()
    stop.start()
    client.answer()
    assert not stop.held
    stop.stop_at_shutdown(lambda timeout_s: client.answer())   # the answer comes while it spins
    assert len(client.sent) == 3 and stop.held and counts['robot_stops'] == 2
    assert ('info', "robot stopped at shutdown: 'effort_controller' deactivated, the robot holds the arm") \
        in node.logger.lines
