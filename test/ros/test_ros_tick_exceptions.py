"""An exception inside a tick (here: the law's step raising, as a bug would) on either transport:
zero is commanded at once, the exception is counted and logged, the fault is latched (states are
answered with zero), the loop goes on, and ~/rearm arms again. The node runs in this process (its
own rclpy context, on the test's domain) so that its law can be made to fail."""
import threading

import pytest
import rclpy
from rclpy.context import Context
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.ros import controller_node
from sit_controller.ros.loop import rt

from ros_helpers import CONTROLLER_PARAMS, HOME_Q, JOINTS, ZERO, Probe, next_domain_id, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)
Q_OFF = list(HOME_Q)
Q_OFF[1] += 0.005


def inject_failure(node, calls: dict, monkeypatch) -> None:
    """The 6th law tick raises: the law ticks in controller.tick, and on the fast path's usual states in
    the good path's one call (ros.loop.good_path)."""
    def failing(law_tick):
        def tick(*args):
            calls['n'] += 1
            if calls['n'] == 6:
                raise RuntimeError('injected failure in the law')
            return law_tick(*args)
        return tick

    monkeypatch.setattr(node.controller, 'tick', failing(node.controller.tick))
    if node.good_path is not None:
        monkeypatch.setattr(node.good_path, 'tick', failing(node.good_path.tick))


@pytest.mark.parametrize('executor', ['fast', 'stock'])
def test_an_exception_in_a_tick_latches_a_zero_command_without_stopping_the_loop(executor, monkeypatch):
    monkeypatch.setattr(rt, 'tune_process', dict)      # no gc.freeze / switch interval in pytest
    domain_id = next_domain_id()
    probe = Probe(domain_id)
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               args=['--ros-args', '--params-file', str(CONTROLLER_PARAMS), '-p', f'executor:={executor}',
                     '-p', 'reference.type:=hold', '-p', 'tbg.T_s:=[0.05]', '-p', 'state_timeout_s:=5.0'])
    node = controller_node.ControllerNode(context=context)
    runner = threading.Thread(target=node.run, daemon=True)
    commands = probe.collect(Float64MultiArray, COMMAND_TOPIC)
    pub = probe.publisher(JointState, STATE_TOPIC)
    calls = {'n': 0}
    inject_failure(node, calls, monkeypatch)
    runner.start()
    t = [1.0]

    def send():
        t[0] += 0.001
        n = len(commands)
        msg = JointState(name=JOINTS, position=Q_OFF, velocity=[0.0] * len(JOINTS))
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1, round((t[0] - 1.0) * 1e9)
        pub.publish(msg)
        assert wait_for(lambda: len(commands) > n), (executor, len(commands))

    try:
        assert wait_for(lambda: pub.get_subscription_count() >= 1 and node.transport.state_publishers() >= 1
                        and probe.matched(COMMAND_TOPIC))
        for _ in range(5):
            send()
        assert abs(commands[-1].data[1]) > 0.0                  # the law commands
        send()                                                  # its step raises
        assert list(commands[-1].data) == ZERO
        assert node.counts['tick_exceptions'] == 1 and node.supervisor.mode == 'faulted'
        for _ in range(3):                                      # the loop goes on, answering with zero
            send()
            assert list(commands[-1].data) == ZERO
        assert runner.is_alive() and calls['n'] == 6            # no law step while latched
        response = probe.call(Trigger, '/sit_controller/rearm', Trigger.Request())
        assert response.success, response.message
        send()
        send()
        assert calls['n'] == 8 and abs(commands[-1].data[1]) > 0.0   # controlling again
        assert (node.good_path is None) == (executor == 'stock')
        assert node.good_path is None or node.good_path.ticks >= 6      # the fast path's usual ticks took it
    finally:
        node.request_stop()
        runner.join(10.0)
        node.destroy_node()
        rclpy.shutdown(context=context)
        probe.close()
    assert not runner.is_alive()
