"""The simulated cell of sit_controller.cell comes up and the controller arms: started as processes from
the description (what the tests start), and, where launch_ros is importable, by launch/sim.launch.py
itself (installed by setup.py into a prefix, run by launch's LaunchService) and stopped with SIGINT to its
process group, as Ctrl-C does: every node ends cleanly and the controller's stop is answered (the arm held)."""
import os
import shutil
import signal
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticArray

from sit_controller import cell, processes
from sit_controller.contract.topics import DIAGNOSTICS_TOPIC

from ros_helpers import ROOT, diagnostics_values, next_domain_id, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

RUN_LAUNCH = ('import sys, launch; service = launch.LaunchService(argv=sys.argv[2:]); '
              'service.include_launch_description(launch.actions.IncludeLaunchDescription('
              'launch.launch_description_sources.PythonLaunchDescriptionSource(sys.argv[1]), '
              'launch_arguments=[a.split(":=", 1) for a in sys.argv[2:]])); sys.exit(service.run())')


def test_the_cell_started_from_its_description_arms_the_controller(ros_domain):
    _, start, probe = ros_domain
    diagnostics = probe.collect(DiagnosticArray, DIAGNOSTICS_TOPIC)
    nodes = {node.name: start(node.module, node.ros_args(), node.name) for node in cell.sim_cell()}
    assert list(nodes) == [cell.BRIDGE, cell.GUARD, cell.CONTROLLER]
    armed = lambda: diagnostics_values(diagnostics, cell.CONTROLLER).get('armed') == 'True'
    up = lambda: all(diagnostics_values(diagnostics, name) for name in (cell.BRIDGE, cell.GUARD))
    assert wait_for(lambda: armed() and up(), 120.0), {name: node.tail() for name, node in nodes.items()}
    assert all(node.alive() for node in nodes.values())


def _install(tmp_path):
    """setup.py install of a copy of the checkout into a prefix (what colcon's ament_python build does): its
    share/ holds the launch files, its lib/sit_controller the executables launch_ros finds by the ament index."""
    src, prefix = tmp_path / 'src', tmp_path / 'install'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', 'results', 'ws', '*.egg-info', '__pycache__', '.pytest_cache',
        'node_modules'))
    subprocess.run([sys.executable, 'setup.py', '-q', 'install', '--prefix', str(prefix),
                    '--single-version-externally-managed', '--record', str(tmp_path / 'files.txt')],
                   cwd=src, check=True, capture_output=True, timeout=300)
    site, = prefix.glob('lib/python*/site-packages')
    return prefix, site


def test_sigint_to_sim_launch_py_ends_the_running_cell_with_the_arm_held(tmp_path):
    pytest.importorskip('launch_ros')
    prefix, site = _install(tmp_path)
    env = processes.ros_environment(next_domain_id())
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(filter(None, [str(prefix), env.get('AMENT_PREFIX_PATH')]))
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(site), env.get('PYTHONPATH')]))
    launch_file = prefix / 'share' / 'sit_controller' / 'launch' / 'sim.launch.py'
    log_path = tmp_path / 'launch.log'
    with log_path.open('w') as log:
        launcher = subprocess.Popen([sys.executable, '-c', RUN_LAUNCH, str(launch_file)], env=env, stdout=log,
                                    stderr=subprocess.STDOUT, cwd=tmp_path, start_new_session=True)
    text = lambda: log_path.read_text(errors='replace')
    try:
        assert wait_for(lambda: 'armed on the first valid state' in text() or launcher.poll() is not None, 120.0), \
            text()
        assert 'armed on the first valid state' in text(), text()
        for executable in ('sim_bridge', 'command_guard', 'controller_node'):
            assert f'[{executable}-' in text() and 'process started' in text(), text()
        os.killpg(launcher.pid, signal.SIGINT)               # Ctrl-C: the whole group, the nodes with launch
        assert launcher.wait(60.0) == 0, text()
        assert text().count('process has finished cleanly') == 3, text()
        assert 'robot stopped at shutdown' in text(), text()
    finally:
        if launcher.poll() is None:
            os.killpg(launcher.pid, signal.SIGKILL)
            launcher.wait()
