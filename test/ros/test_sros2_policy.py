"""config/sros2/policy.xml (SROS2 access control, format 0.2.0) names exactly the topics and services
the nodes create: derived here from the nodes themselves (controller with use_sim_time, bridge,
command guard), not from a hand-written list. The Fast DDS wheel installed here has no security
plugins, so enforcement itself cannot be tested on this machine (docs/safety.md)."""
from xml.etree import ElementTree

import pytest

from sit_controller.contract.topics import COMMAND_TOPIC

from ros_helpers import ROOT, next_domain_id

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

rclpy = pytest.importorskip('rclpy')
from rclpy.context import Context
from rclpy.parameter import Parameter

POLICY = ROOT / 'config' / 'sros2' / 'policy.xml'
ENCLAVE_OF = {'action_server': 'sim_bridge'}   # a node in another node's process: that process's enclave
RCL_INTERNAL_PUBLISHERS = {'/rosout'}     # rcl's logging publisher: not a Publisher object of the node


def policy_profiles() -> dict:
    """node -> {'publish', 'subscribe', 'reply', 'request', 'execute'}: sets of absolute names (~ expanded)."""
    root = ElementTree.parse(POLICY).getroot()
    assert root.tag == 'policy' and root.get('version') == '0.2.0'
    profiles = {}
    for enclave in root.find('enclaves'):
        assert enclave.tag == 'enclave' and enclave.get('path', '').startswith('/sit_controller/')
        for profile in enclave.find('profiles'):
            node, ns = profile.get('node'), profile.get('ns')
            assert ns == '/' and enclave.get('path') == f'/sit_controller/{ENCLAVE_OF.get(node, node)}'
            rules = {'publish': set(), 'subscribe': set(), 'reply': set(), 'request': set(), 'execute': set()}
            for group in profile:
                assert group.tag in ('topics', 'services', 'actions'), group.tag
                (permission, value), = group.attrib.items()
                assert value == 'ALLOW' and permission in rules
                for name in group:
                    assert name.tag == group.tag[:-1]
                    text = name.text.strip()
                    rules[permission].add(f'/{node}/{text[2:]}' if text.startswith('~/') else text)
            profiles[node] = rules
    return profiles


def node_entities(node, actions=()) -> dict:
    """The node's names by permission; `actions`: the action servers it executes (rclpy lists none)."""
    return {'publish': {p.topic_name for p in node.publishers} | RCL_INTERNAL_PUBLISHERS,
            'subscribe': {s.topic_name for s in node.subscriptions},
            'reply': {node.resolve_service_name(s.srv_name) for s in node.services},
            'request': {node.resolve_service_name(c.srv_name) for c in node.clients},
            'execute': set(actions)}


def test_the_policy_names_exactly_the_entities_of_each_node():
    from sim_bridge.bridge_node import BridgeNode
    from sit_controller.ros.command_guard import CommandGuard
    from sit_controller.ros.controller_node import ControllerNode

    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    try:
        derived = {}
        for factory, kwargs in ((ControllerNode, {'parameter_overrides': [Parameter('use_sim_time', value=True)]}),
                                (BridgeNode, {}), (CommandGuard, {})):
            node = factory(context=context, **kwargs)
            derived[node.get_name()] = node_entities(node)
            if isinstance(node, BridgeNode):      # its error-recovery action server node
                derived[node.recovery.node.get_name()] = node_entities(node.recovery.node,
                                                                       [node.recovery.action_name])
                node.recovery.destroy()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert policy_profiles() == derived
    assert '/sit_controller/rearm' in derived['sit_controller']['reply']      # the derivation sees them
    assert COMMAND_TOPIC in derived['command_guard']['publish']
    assert derived['action_server']['execute'] == {'/action_server/error_recovery'}
