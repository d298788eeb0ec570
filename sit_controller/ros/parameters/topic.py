"""The controller node's parameter document, published live:

    pub  ~/parameters   std_msgs/String: the law's parameters in force, ROS params-file YAML (the very
                        message the node's bag records, bag.controller_log.parameters_message),
                        reliable and transient local (a late subscriber gets the last one); at start
                        and after each accepted change only, never per tick

so that what reads a bag's `<node>/parameters` (the Foxglove layout's user script) reads a running node too.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from std_msgs.msg import String

from sit_controller.bag.controller_log import parameters_message
from sit_controller.contract.topics import PARAMETERS_TOPIC
from sit_controller.ros.qos import PARAMETERS_QOS


class ParametersTopic:
    """The node's `~/parameters` publisher; `publish(flat)` returns the serialized message it sent."""

    def __init__(self, node, node_name: str):
        self._node_name = node_name
        self.publisher = node.create_publisher(String, PARAMETERS_TOPIC, PARAMETERS_QOS)

    def publish(self, flat: Mapping[str, Any]) -> bytes:
        """Publish the parameter document of `flat` (the bag's format); returns the serialized message."""
        data = parameters_message(self._node_name, flat)
        self.publisher.publish(data)
        return data
