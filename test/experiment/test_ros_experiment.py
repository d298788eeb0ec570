"""Paper case a through the two ROS nodes in lockstep (sit-experiment --transport ros): the same
bounds as in process, and the same computation (max_err_after_T agrees to 1e-6 rad)."""
import json
import os
import subprocess
import sys

import pytest

from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.runner import run_in_process
from sit_controller.experiment.scenario import load_scenario

from ros_helpers import ROOT, next_domain_id

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

SCENARIO = ROOT / 'config' / 'experiments' / 'joint_space.yaml'


@pytest.fixture(scope='module')
def ros_run(tmp_path_factory):
    """The run with a budget of its own (--timeout-s): these tests check what it computes; the bound
    of the default budget (duration + 60 s) is the last test's."""
    out = tmp_path_factory.mktemp('ros_case_a')
    env = dict(os.environ, SIT_ROS_DOMAIN_ID=str(next_domain_id()))
    done = subprocess.run([sys.executable, '-m', 'sit_controller.experiment.cli', str(SCENARIO),
                           '--transport', 'ros', '--out', str(out), '--timeout-s', '300'],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=400, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return out, json.loads((out / 'summary.json').read_text())


def test_sit_experiment_transport_ros_writes_its_outputs(ros_run):
    out, summary = ros_run
    assert summary['transport'] == 'ros' and summary['ticks'] == 8000
    assert summary['node_exit_codes'] == {'bridge': 0, 'controller': 0}
    assert (out / 'errors.png').exists()
    assert (out / 'ros' / 'controller_params.yaml').exists() and (out / 'ros' / 'bridge.log').exists()


def test_case_a_over_ros_meets_the_bounds(ros_run):
    _, summary = ros_run
    assert summary['lockstep_misses'] == 0
    assert summary['settle_time_s'] is not None and summary['settle_time_s'] <= summary['T_s'] == 4.0
    assert summary['max_err_after_T'] <= 0.01
    assert summary['max_pos_violation_rad'] == 0.0 and summary['max_vel_violation_rad_s'] == 0.0
    assert summary['max_torque_ratio'] <= 1.0 and summary['max_torque_rate_nm_s'] <= 1000.0
    assert summary['barrier_breaches'] == 0


def test_case_a_over_ros_matches_in_process(ros_run):
    _, summary = ros_run
    recording, wall_time_s = run_in_process(load_scenario(SCENARIO))
    in_process = summarize(recording, scenario='joint_space', controller='sit', tolerance=0.01,
                           wall_time_s=wall_time_s)
    assert summary['max_err_after_T'] == pytest.approx(in_process['max_err_after_T'], abs=1e-6)
    assert summary['settle_time_s'] == in_process['settle_time_s']
    assert summary['replans'] == in_process['replans'] is not None      # carried by the telemetry
    for key in ('command_delay_ticks', 'friction_residual_fraction'):     # the same simulated robot
        assert summary[key] == in_process[key] is not None


def test_a_run_that_cannot_progress_ends_within_its_duration_plus_60_s_naming_the_reason(tmp_path, monkeypatch):
    """One CPU-bound process per core, and a bridge that never steps (alive, silent: a stalled
    simulator): the run ends with RosTransportError saying what it waited for and how far it got,
    within duration + 60 s of wall time (the bound the run promises), nodes stopped included."""
    import dataclasses
    import time

    from sit_controller import processes
    from sit_controller.experiment import ros_runner

    scenario = dataclasses.replace(load_scenario(SCENARIO), duration_s=1.0)
    launch = processes.NodeGroup.launch

    def stalled_bridge(group, name, argv):
        if name == 'bridge':
            argv = [sys.executable, '-c', 'import time; time.sleep(600)']
        return launch(group, name, argv)

    monkeypatch.setattr(processes.NodeGroup, 'launch', stalled_bridge)
    burners = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(os.cpu_count() or 1)]
    try:
        started = time.monotonic()
        with pytest.raises(ros_runner.RosTransportError, match='receiving 1000 telemetry ticks: 0 received'):
            ros_runner.run_over_ros(scenario, tmp_path, domain_id=next_domain_id())
        elapsed_s = time.monotonic() - started
    finally:
        for burner in burners:
            burner.kill()
            burner.wait()
    assert elapsed_s <= scenario.duration_s + 60.0, elapsed_s
