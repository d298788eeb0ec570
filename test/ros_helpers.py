"""Launch-free ROS test helpers: a domain per test, node subprocesses, a probe node in a thread.

Every test gets its own ROS_DOMAIN_ID (sit_controller.processes: the test range 1..49, or
$SIT_TEST_DOMAIN_RANGE) with localhost-only discovery; node processes run in their own process group
and are always killed by the fixture's finalizer. The probe is an rclpy node in its own Context,
spun in a background thread.
"""
from __future__ import annotations

import ast
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy

from sit_controller import models, processes
from sit_controller.contract.topics import PARAMETERS_TOPIC, STATE_TOPIC, TELEMETRY_TOPIC, own_topic
from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.processes import NodeProcess
from sit_controller.ros.diagnostics import status_values
from sit_controller.ros.loop.rt import ExecutorThread

ROOT = Path(__file__).resolve().parents[1]
CONTROLLER_PARAMS = ROOT / 'config' / 'controller_joint_space.yaml'
HOME_Q = [float(v) for v in models.HOME_Q]
JOINTS = list(models.JOINT_NAMES)
ZERO = [0.0] * len(JOINTS)              # the zero command, as a list of efforts
TELEMETRY = own_topic(CONTROLLER_NODE_NAME, TELEMETRY_TOPIC)        # /sit_controller/telemetry
PARAMETERS = own_topic(CONTROLLER_NODE_NAME, PARAMETERS_TOPIC)      # /sit_controller/parameters

processes.use_discovery_range()
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def joint_state(stamp_s: float, position, velocity, names=JOINTS):
    """A sensor_msgs/JointState stamped stamp_s (rounded to the ns) with these names, positions, velocities."""
    from sensor_msgs.msg import JointState
    msg = JointState(name=list(names), position=[float(v) for v in position], velocity=[float(v) for v in velocity])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(stamp_s * 1e9), 1_000_000_000)
    return msg


def next_domain_id() -> int:
    """A fresh id of the test range (processes.domain_id('test'))."""
    return processes.domain_id('test')


def start_node(module: str, ros_args: list[str], domain_id: int, log_path: Path, prefix=()) -> NodeProcess:
    """`[prefix] python -m module --ros-args ros_args` on domain_id, output to log_path (the caller kills it);
    prefix: e.g. threads.realtime_launch_prefix's chrt."""
    return NodeProcess(Path(log_path).stem, processes.node_argv(module, ros_args, prefix),
                       processes.ros_environment(domain_id), log_path)


def wait_for(condition, timeout_s: float = 20.0, period_s: float = 0.02) -> bool:
    """Poll condition() until true or timeout (the tests never assert on how long it took)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(period_s)
    return bool(condition())


class Probe:
    """A test-side node on the test's domain, spun in a background thread."""

    def __init__(self, domain_id: int):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('probe', context=self.context)
        # at normal priority: a lowered test probe could miss messages on a loaded machine
        self.spinner = ExecutorThread(self.node, period_s=0.02, background=False).start()
        self.subscriptions: dict = {}         # topic -> the collecting subscription
        self._action_clients: dict = {}       # action name -> its ActionClient
        self.feeders: list = []               # StateFeeders on this probe: stopped before it closes

    def collect(self, msg_type, topic: str, qos=RELIABLE) -> list:
        messages: list = []
        self.subscriptions[topic] = self.node.create_subscription(msg_type, topic, messages.append, qos)
        return messages

    def matched(self, topic: str) -> bool:
        """The collecting subscription of `topic` is matched with at least one publisher."""
        return self.subscriptions[topic].get_publisher_count() >= 1

    def publisher(self, msg_type, topic: str, qos=RELIABLE):
        return self.node.create_publisher(msg_type, topic, qos)

    def call(self, srv_type, name: str, request, timeout_s: float = 20.0):
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout_s), f'service {name} not available'
        future = client.call_async(request)
        assert wait_for(future.done, timeout_s), f'service {name} did not answer'
        return future.result()

    def error_recovery(self, name: str = '/action_server/error_recovery', timeout_s: float = 20.0) -> int:
        """Send one franka_msgs/action/ErrorRecovery goal (what `ros2 action send_goal NAME
        franka_msgs/action/ErrorRecovery {}` does) through one client per action name, kept for the
        probe's life; returns its final GoalStatus status."""
        from franka_msgs.action import ErrorRecovery
        from rclpy.action import ActionClient
        if name not in self._action_clients:
            self._action_clients[name] = ActionClient(self.node, ErrorRecovery, name)
        status = self.spinner.send_goal(self._action_clients[name], ErrorRecovery.Goal(), timeout_s)
        assert status is not None, f'action {name}: no server, the goal refused or no result within {timeout_s:g} s'
        return status

    def set_parameters(self, node_name: str, values: dict):
        """SetParameters service (what `ros2 param set` calls); returns the results."""
        from rcl_interfaces.srv import SetParameters
        request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                    for k, v in values.items()])
        return self.call(SetParameters, f'/{node_name}/set_parameters', request).results

    def set_parameters_atomically(self, node_name: str, values: dict):
        """SetParametersAtomically: all of them or none; returns the one result."""
        from rcl_interfaces.srv import SetParametersAtomically
        request = SetParametersAtomically.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                              for k, v in values.items()])
        return self.call(SetParametersAtomically, f'/{node_name}/set_parameters_atomically', request).result

    def get_parameters(self, node_name: str, names: list[str]) -> dict:
        from rcl_interfaces.srv import GetParameters
        response = self.call(GetParameters, f'/{node_name}/get_parameters', GetParameters.Request(names=names))
        return {name: parameter_value_to_python(value) for name, value in zip(names, response.values, strict=True)}

    def dump_parameters(self, node_name: str) -> str:
        """What `ros2 param dump /node_name` prints (ros2param's dump verb, Jazzy): ListParameters, one
        GetParameters call for all names sorted, the values nested at the dots under
        {/node_name: {ros__parameters: ...}}, yaml.dump(default_flow_style=False)."""
        from rcl_interfaces.srv import GetParameters, ListParameters
        names = sorted(self.call(ListParameters, f'/{node_name}/list_parameters',
                                 ListParameters.Request()).result.names)
        values = self.call(GetParameters, f'/{node_name}/get_parameters', GetParameters.Request(names=names)).values
        nested: dict = {}
        for name, value in zip(names, values, strict=True):
            *parents, leaf = name.split('.')
            section = nested
            for key in parents:
                section = section.setdefault(key, {})
            section[leaf] = parameter_value_to_python(value)
        return yaml.dump({f'/{node_name}': {'ros__parameters': nested}}, default_flow_style=False)

    def close(self) -> None:
        for feeder in self.feeders:           # a test that failed before its feeder.stop(): its thread
            feeder.stop()                     # would publish on a destroyed publisher (InvalidHandle)
        self.spinner.stop()
        self.spinner.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


class StateFeeder:
    """Publishes a constant JointState at ~rate_hz with stamps t0 + k / rate_hz, in a thread."""

    def __init__(self, probe: Probe, q, *, names=JOINTS, prefix: str = '', order=None, rate_hz: float = 200.0,
                 topic: str = STATE_TOPIC):
        from sensor_msgs.msg import JointState
        self._pub = probe.publisher(JointState, topic)
        order = list(order) if order is not None else list(range(len(names)))
        self._msg_type = JointState
        self.names = [prefix + names[i] for i in order]
        self.q = [float(q[i]) for i in order]
        self.period_s = 1.0 / rate_hz
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        probe.feeders.append(self)
        self._thread.start()

    def _run(self) -> None:
        msg = self._msg_type(name=self.names, position=self.q, velocity=[0.0] * len(self.q))
        t0_ns = 1_000_000_000
        while not self._stop.is_set():
            ns = t0_ns + int(self.sent * self.period_s * 1e9)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            self._pub.publish(msg)
            self.sent += 1
            time.sleep(self.period_s)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)


def diagnostics_values(messages: list, prefix: str) -> dict:
    """ros.diagnostics.status_values of the latest DiagnosticStatus whose name starts with prefix ({} if none)."""
    for array in reversed(messages):
        for status in array.status:
            if status.name.startswith(prefix):
                return status_values(status)
    return {}


def diagnostics_array(values: dict, key: str) -> np.ndarray:
    """The array a node publishes as the text of one diagnostic value (e.g. '[0.1, 0.2]')."""
    return np.array(ast.literal_eval(values[key]))


@pytest.fixture
def ros_domain(tmp_path):
    """(domain_id, start(module, ros_args, name) -> NodeProcess, probe); everything cleaned up. The nodes are
    one processes.NodeGroup, their logs tmp_path/<name>.log."""
    domain_id = next_domain_id()
    nodes = processes.NodeGroup(processes.ros_environment(domain_id), tmp_path)
    probe = Probe(domain_id)

    def start(module: str, ros_args: list[str], name: str, prefix=()) -> NodeProcess:
        return nodes.launch(name, processes.node_argv(module, ros_args, prefix))

    try:
        yield domain_id, start, probe
    finally:
        nodes.kill()
        probe.close()
