"""The in-process tick probe (bench/node_tick.py) closes the plant through the node: every state is
answered by a command, the law steps, and the node path (up to the command) is a part of its tick
in every sample. No timing asserted."""
import numpy as np
import pytest

from sit_controller.bench import node_tick
from sit_controller.ros.loop import rt

from ros_helpers import next_domain_id

pytestmark = pytest.mark.ros          # starts ROS contexts (make test-fast skips)


def test_node_tick_answers_every_state_timing_its_path_inside_the_tick(monkeypatch):
    monkeypatch.setattr(rt, 'tune_process', dict)      # no gc.freeze / switch interval in pytest
    result = node_tick.measure(ticks=60, gap_us=0.0, rounds=1, domain_id=next_domain_id())
    assert result['commands_taken'] == 60
    assert result['counts']['ticks'] >= 60 + 60 + 60 and result['counts'].get('tick_exceptions', 0) == 0
    assert result['node_path_us']['n'] == result['node_tick_us']['n'] == 60
    assert result['node_path_us']['max'] <= result['node_tick_us']['max']
    # armed, every state takes the good path: one compiled call, then the command's publish
    assert {'good path (decode, judge, law, encode: one compiled call)', 'command publish (good path)',
            'telemetry (pack + publish)'} <= set(result['steps_us_p50'])
    assert all(np.isfinite(v) and v > 0 for v in result['steps_us_p50'].values())
