"""sit_controller.contract.topics: the names every node's topic parameters default to."""
from sim_bridge.params import BRIDGE_PARAMETERS
from sit_controller.contract.topics import (
    COMMAND_TOPIC,
    ROBOT_STATE_TOPIC,
    STATE_TOPIC,
    TELEMETRY_TOPIC,
    own_topic,
)
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS, GUARD_PARAMETERS


def defaults(table):
    return {spec.name: spec.default for spec in table}


def test_the_bridge_defaults_to_the_controllers_topics():
    controller, bridge = defaults(CONTROLLER_NODE_PARAMETERS), defaults(BRIDGE_PARAMETERS)
    assert controller['state_topic'] == bridge['state_topic'] == STATE_TOPIC
    assert controller['command_topic'] == bridge['command_topic'] == COMMAND_TOPIC
    assert bridge['robot_state_topic'] == ROBOT_STATE_TOPIC


def test_the_guard_watches_the_controllers_command_topic():
    assert defaults(GUARD_PARAMETERS)['command_topic'] == COMMAND_TOPIC


def test_a_nodes_own_topic_resolves_under_its_name():
    assert own_topic('sit_controller', TELEMETRY_TOPIC) == '/sit_controller/telemetry'
    assert own_topic('/sit_controller', TELEMETRY_TOPIC) == '/sit_controller/telemetry'
