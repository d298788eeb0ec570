"""sit-bench --quick runs end to end and reports every key as a finite number (no timing asserted:
benchmarks report, tests do not time)."""
import json
import math
import os
import subprocess
import sys

import pytest

from sit_controller.bench.cli import KEYS

from ros_helpers import ROOT, next_domain_id

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)


def test_sit_bench_quick_reports_every_key(tmp_path):
    out = tmp_path / 'bench.json'
    env = dict(os.environ, SIT_ROS_DOMAIN_ID=str(next_domain_id()))
    done = subprocess.run([sys.executable, '-m', 'sit_controller.bench.cli', '--quick', '--out', str(out)],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(out.read_text())
    for key in KEYS:
        assert isinstance(result[key], (int, float)) and math.isfinite(result[key]), (key, result.get(key))
    for key in ('logging_us_per_tick_p50', 'logging_us_per_tick_p99', 'bridge_cpu_fraction'):
        assert math.isfinite(result[key]), key
    assert result['law_joint_us']['p50_spread'][0] <= result['law_joint_us']['p50_spread'][1]
    # each condition's floor and pair ran in it, the awake and loaded ones beside one busy process per CPU
    # (the awake and loaded ones in paired rounds: bench.paired, 2 rounds under --quick)
    details = result['details']
    runs = [('idle', details['floor']), ('idle', details['realtime_fast'])]
    for condition in ('awake', 'loaded'):
        assert len(details[f'{condition}_rounds']) == 2
        assert len(result[f'{condition}_rt_latency_over_floor_p50_rounds']) == 2
        runs += [(condition, r[run]) for r in details[f'{condition}_rounds'] for run in ('floor', 'pair')]
    for condition, run in runs:
        assert run['condition'] == condition
        assert run['load_processes'] == (0 if condition == 'idle' else len(os.sched_getaffinity(0)))
