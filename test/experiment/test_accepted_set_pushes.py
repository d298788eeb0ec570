"""A small draw of the property search over the whole accepted set (config/sweeps/accepted_set_pushes.yaml): runs of
the shipped sweep, each with its own gain set drawn from the accepted set, judged by the sweep's verdict (no
position or velocity limit crossed); the full 2100 runs are `sit-sweep config/sweeps/accepted_set_pushes.yaml`."""
import pytest

from sit_controller.experiment.sweep import BASE_AXIS_KEY, load_sweep
from sit_controller.experiment.sweep_cli import execute_run
from sit_controller.paths import config_dir

SWEEP = load_sweep(config_dir() / 'sweeps' / 'accepted_set_pushes.yaml')
SMALL_DRAW = SWEEP.runs[::300]      # every 300th run of the plan: both bases, every delay, several pushes


def test_the_sweep_draws_each_run_its_own_accepted_set_on_both_spaces():
    assert len(SWEEP.runs) >= 2000 and SWEEP.draws
    assert {run.params[BASE_AXIS_KEY] for run in SWEEP.runs} == {'../experiments/joint_space_push.yaml',
                                                                   '../experiments/task_space_push.yaml'}
    assert sorted({run.params['plant.command_delay_ticks'] for run in SWEEP.runs}) == [0, 1, 2]
    assert {run.params[BASE_AXIS_KEY] for run in SMALL_DRAW} == {run.params[BASE_AXIS_KEY] for run in SWEEP.runs}


@pytest.mark.parametrize('index', range(len(SMALL_DRAW)))
def test_an_accepted_set_under_the_push_set_crosses_no_limit(index):
    run = SMALL_DRAW[index]
    outcome = execute_run(run.scenario, SWEEP.controller, run.draw)
    assert 'summary' in outcome, outcome.get('error')
    passed, _, rule = SWEEP.verdict.judge(outcome['summary'])
    assert passed, (rule, run.params[BASE_AXIS_KEY], run.params['plant.wrench_pulses'][0], outcome['drawn'])
