"""`python -m sit_controller.ros.loop.warmup` (run by `make` after core.warmup) fills numba's cache with the
controller node's own compiled entries: in a fresh cache, a controller node built after the two
warm-ups, in another process, loads both of its fast-path entries and compiles neither."""
import json
import subprocess
import sys

import pytest

from sit_controller import processes
from sit_controller.paths import config_dir

PARAMS = config_dir() / 'controller_joint_space.yaml'
NODE_PROBE = f'''
import json, rclpy
from rclpy.context import Context
from sit_controller.ros.controller_node import ControllerNode
from sit_controller.ros.loop.good_path import good_path_tick
from sit_controller.ros.loop.raw_state import gather_known_state
context = Context()
rclpy.init(context=context)
node = ControllerNode(context=context, cli_args=['--ros-args', '--params-file', {str(PARAMS)!r}])
assert node.good_path is not None
kernels = {{'good_path_tick': good_path_tick, 'gather_known_state': gather_known_state}}
print(json.dumps({{name: [sum(kernel.stats.cache_hits.values()), sum(kernel.stats.cache_misses.values())]
                  for name, kernel in kernels.items()}}))
node.destroy_node()
rclpy.shutdown(context=context)
'''


@pytest.mark.ros
def test_a_node_built_after_the_warmups_compiles_none_of_its_entries(tmp_path):
    env = processes.ros_environment(processes.domain_id('test'))
    env['SIT_NUMBA_CACHE_DIR'] = str(tmp_path / 'numba')
    for module in ('sit_controller.core.warmup', 'sit_controller.ros.loop.warmup'):
        subprocess.run([sys.executable, '-m', module, str(PARAMS)], env=env, check=True, timeout=600,
                       capture_output=True)
    probe = subprocess.run([sys.executable, '-c', NODE_PROBE], env=env, check=True, timeout=300,
                           capture_output=True, text=True)
    hits_and_misses = json.loads(probe.stdout.strip().splitlines()[-1])
    assert hits_and_misses == {'good_path_tick': [1, 0], 'gather_known_state': [1, 0]}, hits_and_misses
