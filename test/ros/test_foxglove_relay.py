"""Live in Foxglove: the bridge, the controller and sit-foxglove, watched with Foxglove's own client
libraries under node (test/js: @foxglove/ws-protocol, @foxglove/rosmsg, @foxglove/rosmsg2-serialization,
installed by `make test`). Every advertised schema parses, every message decodes, the parameter document
reaches a late subscriber (DDS and WebSocket) and is republished on `ros2 param set`, the shipped
layout reads only topics the relay offers; the rate caps are parsed as documented."""
import json
import re
import shutil
import socket
import subprocess
import sys
import threading

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from sit_controller import processes
from sit_controller.bag import foxglove
from sit_controller.bag.controller_log import parameters_file, recorded_parameters
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.ros import foxglove_relay

from ros_helpers import CONTROLLER_PARAMS, JOINTS, ROOT, wait_for

JS = ROOT / 'test' / 'js'
CLIENT_S = 30.0
NEW_RHO = 5.8
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TOPICS = foxglove_relay.role_topics(STATE_TOPIC, COMMAND_TOPIC, '/sit_controller')


def test_rate_caps_default_per_role():
    caps = foxglove_relay.parse_rate_caps([], TOPICS)
    assert caps[TOPICS['state']] == caps[TOPICS['telemetry']] == foxglove_relay.DEFAULT_CAP_HZ
    assert caps[TOPICS['parameters']] == caps[TOPICS['diagnostics']] == 0.0


def test_a_rate_cap_names_its_topic_or_its_role():
    caps = foxglove_relay.parse_rate_caps([f'{STATE_TOPIC}=20', 'telemetry=0'], TOPICS)
    assert caps[TOPICS['state']] == 20.0 and caps[TOPICS['telemetry']] == 0.0


@pytest.mark.parametrize('bad', ['/elsewhere=10', 'state=-1', 'state=fast', 'state', 'parameters=1'])
def test_a_bad_rate_cap_is_refused_naming_the_allowed_topics(bad):
    with pytest.raises(ValueError, match='TOPIC=HZ') as err:
        foxglove_relay.parse_rate_caps([bad], TOPICS)
    assert STATE_TOPIC in str(err.value)


def _plotted_topic(path: str) -> str:
    """The topic of a plotted path: one the relay offers, or the layout's own script output."""
    return next(t for t in (*TOPICS.values(), foxglove.SCRIPT_TOPIC) if path.startswith(t + '.'))


def test_the_layout_reads_only_topics_the_relay_offers():
    document = foxglove.layout()
    script = document['userNodes']['sit_controller_figures']['sourceCode']
    inputs = json.loads(re.search(r'export const inputs = (\[.*?\]);', script).group(1))
    assert set(inputs) <= set(TOPICS.values())
    assert all(_plotted_topic(path) for path in foxglove.plotted_paths(document))


def test_the_layout_plots_telemetry_indices_inside_its_layout():
    document = foxglove.layout()
    telemetry_paths = [path for path in foxglove.plotted_paths(document) if _plotted_topic(path) == TOPICS['telemetry']]
    assert telemetry_paths
    for path in telemetry_paths:
        index = re.fullmatch(r'\.data\[(\d+)\]', path[len(TOPICS['telemetry']):]).group(1)
        assert int(index) < foxglove.telemetry.SIZE, path


def test_every_panel_has_one_title_for_foxglove_as_for_lichtblick():
    document = foxglove.layout()
    for config in document['configById'].values():
        assert config['foxglovePanelTitle'] == config['lichtblickPanelTitle']
    assert 'linkedGlobalVariables' not in document


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class _Client:
    """node test/js/foxglove_client.js: its JSON lines, read in a thread."""

    def __init__(self, url: str, duration_s: float):
        self.proc = subprocess.Popen(['node', str(JS / 'foxglove_client.js'), url, str(duration_s)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.events: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.events.append(json.loads(line))

    def of(self, kind: str) -> list[dict]:
        return [event for event in self.events if event['event'] == kind]

    def finish(self, timeout_s: float) -> dict:
        self.proc.wait(timeout=timeout_s)
        self._reader.join(timeout=5.0)
        (summary,) = self.of('summary')
        return summary

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()


@pytest.mark.ros
def test_a_foxglove_client_decodes_every_channel_late_parameter_documents_included(
        ros_domain, tmp_path):
    if shutil.which('node') is None or not (JS / 'node_modules').is_dir():
        pytest.fail('node and test/js/node_modules are needed: `make test` installs them (npm ci in test/js)')
    domain_id, start, probe = ros_domain
    start('sim_bridge.bridge_node', ['-p', 'mode:=realtime'], 'bridge')
    start('sit_controller.ros.controller_node', ['--params-file', str(CONTROLLER_PARAMS)], 'controller')
    port = _free_port()
    relay = processes.NodeProcess(
        'relay', [sys.executable, '-m', 'sit_controller.ros.foxglove_relay', '--port', str(port), '--ros-args'],
        processes.ros_environment(domain_id), tmp_path / 'relay.log')
    client = None
    try:
        started = probe.collect(String, TOPICS['parameters'], LATCHED)    # readiness: the node has started
        assert wait_for(lambda: started, 120.0), 'the controller never published its parameters'
        # the subscribers below come late: after the document, once the relay has subscribed to it too
        assert wait_for(lambda: any(info.node_name == foxglove_relay.NODE_NAME for info in
                                    probe.node.get_subscriptions_info_by_topic(TOPICS['parameters'])), 120.0), \
            'the relay never subscribed to the parameters'
        documents = []
        probe.node.create_subscription(String, TOPICS['parameters'], documents.append, LATCHED)
        assert wait_for(lambda: documents, 30.0), 'a late DDS subscriber did not get the parameter document'
        expected = parameters_file(CONTROLLER_PARAMS)
        assert recorded_parameters(documents[0].data)['gains.rho'] == expected['gains.rho'] != NEW_RHO

        client = _Client(f'ws://127.0.0.1:{port}', CLIENT_S)
        assert wait_for(lambda: client.of('parameters'), CLIENT_S), 'the relay did not send the parameter document'
        first = recorded_parameters(client.of('parameters')[0]['data'])
        assert first == recorded_parameters(documents[0].data)

        (result,) = probe.set_parameters('sit_controller', {'gains.rho': NEW_RHO})
        assert result.successful, result.reason
        assert wait_for(lambda: any(recorded_parameters(d.data)['gains.rho'] == NEW_RHO for d in documents), 30.0)
        assert wait_for(lambda: any(recorded_parameters(e['data'])['gains.rho'] == NEW_RHO
                                    for e in client.of('parameters')), CLIENT_S)
        summary = client.finish(CLIENT_S + 30.0)
    finally:
        if client is not None:
            client.kill()
        relay.kill()
    (advertise,) = client.of('advertise')
    channels = {channel['topic']: channel for channel in advertise['channels']}
    assert set(channels) == set(TOPICS.values())
    for role, topic in TOPICS.items():
        channel = channels[topic]
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg')
        assert channel['schemaName'] == foxglove_relay.ROLES[role].type_name
    assert summary['errors'] == []
    assert all(summary['counts'][topic] > 0 for topic in TOPICS.values()), summary['counts']
    state = summary['last'][TOPICS['state']]
    assert state['name'] == JOINTS and len(state['position']) == len(state['velocity']) == len(JOINTS)
    assert len(summary['last'][TOPICS['telemetry']]['data']) == foxglove.telemetry.SIZE
    assert len(summary['last'][TOPICS['command']]['data']) == len(JOINTS)
    # 1 kHz in, at most the cap out (an upper bound: a loaded machine only lowers it)
    assert summary['counts'][TOPICS['state']] <= foxglove_relay.DEFAULT_CAP_HZ * CLIENT_S * 1.2
