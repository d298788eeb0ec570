"""The controller node's reports besides its command: /diagnostics (ros.diagnostics.controller_status,
every diagnostics_period_s and at once on a fault), the law's parameter document on ~/parameters
(ros.parameters.topic: at start and after each accepted live change) and the node's bag (ros.node_bag:
states, commands, telemetry, parameters), with what a live parameter change does to them."""
from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult

from sit_controller.contract.topics import DIAGNOSTICS_TOPIC
from sit_controller.ros import diagnostics
from sit_controller.ros.node_bag import NodeBag
from sit_controller.ros.parameters import live
from sit_controller.ros.parameters.topic import ParametersTopic
from sit_controller.ros.qos import CONTROLLER_QOS


class ControllerReports:
    """The reports of one controller node; `bag` is the node's bag (None when log.enabled is false)."""

    def __init__(self, node, node_name: str, config, wiring: dict, counts: Counter, clock_ns: Callable[[], int]):
        self._node = node
        self.diagnostics_pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._rate = diagnostics.LoopRate(time.monotonic())
        self.parameters_topic = ParametersTopic(node, node_name)
        self.node_bag = NodeBag(wiring, node_name=node_name, fully_qualified_name=node.get_fully_qualified_name(),
                                qos=CONTROLLER_QOS, clock_ns=clock_ns,
                                parameters=self.parameters_topic.publish(config.parameters),
                                logger=node.get_logger(), counts=counts,
                                sim_time=node.get_parameter('use_sim_time').value)
        self.bag = self.node_bag.bag

    def publish_diagnostics(self, controller, state_input, supervisor, counts: Counter, *, age_s: float,
                            state_publishers: int) -> None:
        """Publish the node's status now: its loop rate since the last report (ticks per second of the
        steady clock), the state's age, the bag's state."""
        node = self._node
        status = diagnostics.controller_status(
            node.get_name(), controller, state_input, supervisor, counts,
            rate_hz=self._rate.rate_hz(counts['ticks'], time.monotonic()), age_s=age_s, bag=self.bag,
            log_error=self.node_bag.error(), state_publishers=state_publishers)
        self.diagnostics_pub.publish(diagnostics.array(status, node.get_clock().now().to_msg()))

    def parameters_set(self, controller, parameters) -> SetParametersResult:
        """A live parameter change (ros.parameters.live: all or nothing); a change of the law's parameters
        publishes its new document on ~/parameters and records it in the bag."""
        result, core, node = live.apply(controller, parameters)
        if core:
            document = self.parameters_topic.publish(controller.config.parameters)
            if self.bag:
                self.bag.parameters(document)
        if core or node:
            self._node.get_logger().info(f'parameters set: {sorted(core) + sorted(node)}')
        return result

    def close(self) -> None:
        """Finalize the bag (or report its failure)."""
        self.node_bag.close()
