"""sit_controller.processes: the domain-id policy (ranges, environment overrides, errors) and the
node launcher's clean-up (SIGINT first, then SIGKILL of the whole process group). No ROS process."""
import signal
import sys
import time
from pathlib import Path

import pytest

from sit_controller import processes

RUN_PURPOSES = ('experiment', 'bench', 'soak')


@pytest.fixture
def clean_env(monkeypatch):
    monkeypatch.delenv(processes.DOMAIN_ENV, raising=False)
    monkeypatch.delenv(processes.TEST_RANGE_ENV, raising=False)
    return monkeypatch


def poll(condition, timeout_s: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return bool(condition())


def test_the_purposes_ranges_do_not_overlap():
    ranges = {purpose: set(range(first, first + count)) for purpose, (first, count) in processes.DOMAIN_RANGES.items()}
    purposes = list(ranges)
    for i, a in enumerate(purposes):
        for b in purposes[i + 1:]:
            assert not ranges[a] & ranges[b], (a, b)


def test_each_purpose_picks_inside_its_range(clean_env):
    for purpose, (first, count) in processes.DOMAIN_RANGES.items():
        assert {processes.domain_id(purpose) for _ in range(5)} <= set(range(first, first + count))


def test_sit_ros_domain_id_sets_the_run_domain_but_not_the_tests(clean_env):
    clean_env.setenv(processes.DOMAIN_ENV, '120')
    assert [processes.domain_id(p) for p in RUN_PURPOSES] == [120, 120, 120]
    first, count = processes.DOMAIN_RANGES['test']
    assert first <= processes.domain_id('test') < first + count    # one domain per test, whatever the run's


def test_sit_test_domain_range_moves_only_the_test_range(clean_env):
    clean_env.setenv(processes.TEST_RANGE_ENV, '120:20')
    assert processes.domain_id('test') in range(120, 140)
    assert processes.domain_id('experiment') in range(50, 80)     # the runs keep theirs


def test_each_test_domain_id_is_a_new_one(clean_env):
    clean_env.setenv(processes.TEST_RANGE_ENV, '120:20')
    ids = [processes.domain_id('test') for _ in range(20)]
    assert set(ids) == set(range(120, 140))                       # consecutive tests never share a domain


@pytest.mark.parametrize('variable, value', [
    (processes.DOMAIN_ENV, 'abc'), (processes.DOMAIN_ENV, '-1'), (processes.DOMAIN_ENV, '233'),
    (processes.TEST_RANGE_ENV, '120'), (processes.TEST_RANGE_ENV, '120:0'), (processes.TEST_RANGE_ENV, '230:20')])
def test_an_unusable_override_is_refused_in_one_line_saying_what_is_allowed(clean_env, variable, value):
    clean_env.setenv(variable, value)
    purpose = 'test' if variable == processes.TEST_RANGE_ENV else 'bench'
    with pytest.raises(processes.DomainIdError) as err:
        processes.domain_id(purpose)
    message = str(err.value)
    assert f'{variable}={value!r}' in message and 'allowed' in message and '\n' not in message


def test_node_environment_is_its_domain_with_localhost_discovery():
    env = processes.ros_environment(7, {'ROS_LOCALHOST_ONLY': '1', 'PATH': '/bin'})
    assert env == {'ROS_DOMAIN_ID': '7', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'PYTHONUNBUFFERED': '1',
                   'PATH': '/bin'}


def test_discovery_range_override_is_carried():
    env = processes.ros_environment(7, {processes.DISCOVERY_ENV: 'SUBNET'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_a_discovery_range_typo_is_refused_naming_the_allowed():
    with pytest.raises(ValueError) as err:
        processes.ros_environment(7, {processes.DISCOVERY_ENV: 'localhost'})
    assert f"{processes.DISCOVERY_ENV}='localhost'" in str(err.value) and 'LOCALHOST, SUBNET' in str(err.value)


def python_process(tmp_path: Path, code: str) -> processes.NodeProcess:
    argv = [sys.executable, '-c', code]
    return processes.NodeProcess('probe', argv, processes.ros_environment(1), tmp_path / 'probe.log')


def gone(pid: int) -> bool:
    """No such process, or a zombie waiting for init (it has exited)."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z'
    except (OSError, IndexError):
        return True


def test_stop_lets_the_node_stop_itself_on_sigint(tmp_path):
    node = python_process(tmp_path, (
        'import signal, sys, time\n'
        'signal.signal(signal.SIGINT, lambda *_: (print("safe stop"), sys.exit(0)))\n'
        'print("ready")\n'
        'while True: time.sleep(0.05)\n'))
    try:
        assert poll(lambda: 'ready' in node.log()), node.log()
        assert node.stop() == 0
        assert node.tail(1) == 'safe stop' and not node.alive()
    finally:
        node.kill()


def test_stop_kills_the_whole_group_of_a_node_that_ignores_sigint(tmp_path):
    node = python_process(tmp_path, (
        'import signal, subprocess, sys, time\n'
        'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
        'child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])\n'
        'print("child", child.pid)\n'
        'while True: time.sleep(0.05)\n'))
    try:
        assert poll(lambda: 'child' in node.log()), node.log()
        child_pid = int(node.log().split()[1])
        assert node.stop(timeout_s=0.2) == -signal.SIGKILL
        assert poll(lambda: gone(child_pid)), f'child {child_pid} of the node survived'
        assert node.stop() == -signal.SIGKILL and node.kill() == -signal.SIGKILL    # again: no error
    finally:
        node.kill()


class Described:
    """A node's description as sit_controller.cell.CellNode gives it to NodeGroup.start."""

    module, ros_args, prefix = 'sit_controller.ros.controller_node', lambda self: ['-p', 'a:=1'], lambda self: []


def test_a_group_names_the_node_that_exited_with_its_log(tmp_path):
    group = processes.NodeGroup(processes.ros_environment(1), tmp_path, 'run_')
    try:
        group.launch('quiet', [sys.executable, '-c', 'import time; time.sleep(600)'])
        assert group.exited('warming up') is None
        failed = group.launch('failing', [sys.executable, '-c', 'print("no robot"); raise SystemExit(3)'])
        assert poll(lambda: not failed.alive())
        assert group.exited('warming up') == 'failing exited with 3 while warming up:\nno robot'
        assert (tmp_path / 'run_failing.log').read_text() == 'no robot\n'
    finally:
        group.kill()


def test_a_group_stops_its_nodes_in_start_order_or_reversed(tmp_path):
    group = processes.NodeGroup(processes.ros_environment(1), tmp_path)
    for name in ('controller', 'bridge'):
        group.launch(name, [sys.executable, '-c', 'import time; time.sleep(600)'])
    assert list(group.stop(reverse=True)) == ['bridge', 'controller']
    assert not any(node.alive() for node in group.nodes.values())


def test_a_group_refuses_a_second_node_of_one_name(tmp_path):
    group = processes.NodeGroup(processes.ros_environment(1), tmp_path)
    try:
        group.launch('bridge', [sys.executable, '-c', 'pass'])
        with pytest.raises(ValueError, match="'bridge' started twice"):
            group.launch('bridge', [sys.executable, '-c', 'pass'])
    finally:
        group.kill()


def test_a_described_node_runs_as_python_dash_m_its_module(monkeypatch):
    monkeypatch.setattr(processes, 'node_argv', lambda module, ros_args, prefix: [*prefix, 'python', '-m', module,
                                                                                   '--ros-args', *ros_args])
    assert processes.described_node_argv(Described()) == ['python', '-m', 'sit_controller.ros.controller_node',
                                                          '--ros-args', '-p', 'a:=1']
    assert processes.described_node_argv(Described(), ['chrt', '-f', '10'])[:3] == ['chrt', '-f', '10']
