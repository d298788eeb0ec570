"""The controller node's own bag (log.enabled): complete after SIGINT / SIGTERM, replayable exactly
with the parameters it recorded, and repairable after SIGKILL."""
from __future__ import annotations

import json
import re
import signal
import time

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from std_msgs.msg import Float64MultiArray

from sit_controller.bag.reader import BagReader
from sit_controller.bag.repair import repair
from sit_controller.bag.replay import offline_replay
from sit_controller.contract.topics import COMMAND_TOPIC, DIAGNOSTICS_TOPIC

from ros_helpers import CONTROLLER_PARAMS, PARAMETERS, ROOT, TELEMETRY, diagnostics_values, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)



def run_logged_loop(ros_domain, bag, sim_time_s: float, results=None):
    """Bridge (lockstep, sim_time_s) + controller logging to `bag` (and writing its counts to `results`
    at exit, if given); returns the controller process once the run is over: the bridge steps
    sim_time_s / 1 ms times, so the controller answers exactly that many states. Over = the bridge's
    diagnostics say `finished` (its counted steps are done), not a quiet second of telemetry that a
    slow machine can produce mid-run."""
    _, start, probe = ros_domain
    probe.collect(Float64MultiArray, TELEMETRY)             # matched below: the controller is up
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    results_args = [] if results is None else ['-p', f'results_path:={results}']
    controller = start('sit_controller.ros.controller_node',
                       ['--params-file', str(CONTROLLER_PARAMS), '-p', 'use_sim_time:=true',
                        '-p', 'log.enabled:=true', '-p', f'log.path:={bag}', *results_args], 'controller')
    # the probe must be matched before the (2-3 s) run starts: the bridge waits for the controller only
    assert wait_for(lambda: probe.matched(TELEMETRY), 60.0), controller.log()
    start('sim_bridge.bridge_node', ['-p', 'mode:=lockstep', '-p', f'duration_s:={sim_time_s}'], 'bridge')
    assert wait_for(lambda: diagnostics_values(diagnostics, 'sim_bridge').get('finished') == 'True',
                    60.0 + 30.0 * sim_time_s), controller.log()
    return controller


def mcap_counts(bag) -> dict:
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {}
    with open(bag / info['relative_file_paths'][0], 'rb') as f:
        for _, channel, _, _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']
                      if t['message_count']}
    return counts


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_finalizes_a_node_bag_that_replays_exactly(ros_domain, tmp_path, signum):
    bag, results = tmp_path / 'run', tmp_path / 'results.json'
    controller = run_logged_loop(ros_domain, bag, 2.0, results)
    controller.signal(signum)
    assert controller.wait(30) == 0, controller.log()
    counts, node = mcap_counts(bag), json.loads(results.read_text())['counts']
    assert counts[TELEMETRY] == node['ticks'] == 2000                 # every tick is in the bag,
    # and every command: one per tick, and each zero the node counted (the shutdown's; a stale gap's on a
    # machine loaded enough to stall the bridge that long: the node's answer to it, not a lost message)
    assert node['zero_commands'] >= 1
    assert counts[COMMAND_TOPIC] == node['ticks'] + node['zero_commands'], node
    assert counts[PARAMETERS] >= 1
    result = offline_replay(bag, tmp_path / 'replay')       # recorded parameters, no params file
    assert result['ticks_compared'] == 2000 and result['max_abs_diff_nm'] == 0.0
    changed = yaml.safe_load(CONTROLLER_PARAMS.read_text())
    # 5.82: inside the admissible set (rho <= 6.0; the estimate's rate bound 8.5 > 8)
    changed['/**']['ros__parameters']['gains']['rho'] *= 0.97
    changed_file = tmp_path / 'changed.yaml'
    changed_file.write_text(yaml.safe_dump(changed))
    assert offline_replay(bag, tmp_path / 'changed', changed_file)['max_abs_diff_nm'] > 0.0


def test_sigkill_leaves_a_repairable_bag(ros_domain, tmp_path):
    bag = tmp_path / 'killed'
    diagnostics = ros_domain[2].collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    controller = run_logged_loop(ros_domain, bag, 3.0)

    def all_on_disk() -> bool:
        """The node's own report, made after its last tick (under the node lock, as the ticks): nothing
        queued, everything written in closed, synced chunks. Not a wall-clock wait for the writer."""
        values = diagnostics_values(diagnostics, 'sit_controller')
        return values.get('ticks') == '3000' and values.get('log_messages_queued') == '0' and \
            values.get('log_messages_on_disk') == values.get('log_messages_written')
    assert wait_for(all_on_disk, 60.0), (diagnostics_values(diagnostics, 'sit_controller'), controller.log())
    controller.proc.send_signal(signal.SIGKILL)
    controller.wait(10)
    report = repair(bag)
    assert report['repaired'], report
    reader = BagReader(bag)
    assert sum(1 for m in reader.messages() if m.topic == TELEMETRY) == 3000


def _resolve(message, path: str):
    """A Foxglove message path's field part ('data[5]', 'header.stamp.sec') on a decoded message."""
    value = message
    for part in path.split('.'):
        name, _, index = part.partition('[')
        value = getattr(value, name)
        if index:
            value = value[int(index.rstrip(']'))]
    return value


def test_the_committed_foxglove_layout_is_the_generators_output():
    """config/foxglove/sit_controller.json is foxglove.layout() (its indices follow the telemetry layout)."""
    from sit_controller.bag import foxglove
    committed = json.loads((ROOT / 'config' / 'foxglove' / 'sit_controller.json').read_text())
    assert committed == foxglove.layout(), 'regenerate: python -m sit_controller.bag.foxglove > config/foxglove/...'


def test_the_foxglove_layout_plots_only_what_a_node_bag_holds(ros_domain, tmp_path):
    """Every path the layout plots exists in a bag the node writes: telemetry fields resolve in the
    recorded messages, the user script's inputs are recorded topics (the parameters with every limit
    the script reads), its plotted outputs are fields it publishes. The sim-time bag is dated today."""
    from sit_controller.bag import foxglove

    layout = foxglove.layout()
    bag = tmp_path / 'run'
    started_ns = time.time_ns()
    controller = run_logged_loop(ros_domain, bag, 1.0)
    controller.signal(signal.SIGINT)
    assert controller.wait(30) == 0, controller.log()
    reader = BagReader(bag)
    assert reader.metadata['starting_time']['nanoseconds_since_epoch'] >= started_ns   # not 1970
    last = {}
    for message, decoded in reader.decoded():
        last[message.topic] = decoded
    script = layout['userNodes']['sit_controller_figures']['sourceCode']
    inputs = json.loads(re.search(r'export const inputs = (\[.*?\]);', script).group(1))
    assert set(inputs) <= set(last), inputs
    for key in ('K', *foxglove.LIMIT_NAMES):
        assert re.search(rf'^\s*{key}:\s*\n\s*- ', last[foxglove.PARAMETERS_TOPIC].data, re.MULTILINE), key
    assert re.search(r'export const output = "(.*?)";', script).group(1) == foxglove.SCRIPT_TOPIC
    paths = foxglove.plotted_paths(layout)
    assert paths
    for path in paths:
        topic = next(t for t in (*last, foxglove.SCRIPT_TOPIC) if path.startswith(t + '.'))
        field = path[len(topic) + 1:]
        if topic == foxglove.SCRIPT_TOPIC:
            name, _, index = field.partition('[')
            assert name in foxglove.SCRIPT_FIELDS and (not index or int(index.rstrip(']')) < 7), path
            assert f'{name}:' in script, path
        else:
            assert isinstance(_resolve(last[topic], field), float), path
