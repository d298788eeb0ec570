"""The controller's fast path (executor: fast, serialized states and commands) and the stock rclpy
executor path answer the same states with bit-identical commands and telemetry. Not timed: the test
publishes one state, waits for both answers, then the next."""
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.experiment.runner import CONTROLLER_FACTORIES, build_plant
from sit_controller.experiment.scenario import load_scenario

from ros_helpers import CONTROLLER_PARAMS, JOINTS, ROOT, TELEMETRY, Probe, next_domain_id, start_node, wait_for

pytestmark = pytest.mark.ros          # starts ROS processes / contexts (make test-fast skips)

MODULE = 'sit_controller.ros.controller_node'
TICKS = 150


def closed_loop_states(ticks: int):
    """States of an in-process closed-loop run of case a (the law is active: real commands)."""
    scenario = load_scenario(ROOT / 'config' / 'experiments' / 'joint_space.yaml')
    controller = CONTROLLER_FACTORIES['sit'](scenario.controller_config())
    plant = build_plant(scenario)
    states = []
    for k in range(ticks):
        t_s, q, dq, tau = plant.observe()
        if k == 0:
            controller.arm(t_s, q, dq)
        states.append((k, q.copy(), dq.copy(), tau.copy()))
        plant.step(controller.step(t_s, q, dq))
    return states


def test_the_stock_path_gives_the_fast_paths_commands(ros_domain, tmp_path):
    _, start, probe_fast = ros_domain
    probe_stock = Probe(next_domain_id())
    stock = start_node(MODULE, ['--params-file', str(CONTROLLER_PARAMS), '-p', 'executor:=stock',
                                '-p', 'state_timeout_s:=10.0'], probe_stock.context.get_domain_id(),
                       tmp_path / 'stock.log')
    try:
        start(MODULE, ['--params-file', str(CONTROLLER_PARAMS), '-p', 'executor:=fast',
                       '-p', 'state_timeout_s:=10.0'], 'fast')
        sides = {}
        for name, probe in (('fast', probe_fast), ('stock', probe_stock)):
            sides[name] = {'commands': probe.collect(Float64MultiArray, COMMAND_TOPIC),
                           'telemetry': probe.collect(Float64MultiArray, TELEMETRY),
                           'pub': probe.publisher(JointState, STATE_TOPIC)}
        assert wait_for(lambda: all(s['pub'].get_subscription_count() >= 1 for s in sides.values())), stock.log()
        order = list(reversed(range(7)))           # joints matched by name: a permuted message
        for k, q, dq, tau in closed_loop_states(TICKS):
            msg = JointState(name=[JOINTS[i] for i in order], position=q[order].tolist(),
                             velocity=dq[order].tolist(), effort=tau[order].tolist())
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
            for side in sides.values():
                side['pub'].publish(msg)
            assert wait_for(lambda k=k: all(len(s['commands']) >= k + 1 for s in sides.values()), 10.0), \
                (k, {n: len(s['commands']) for n, s in sides.items()})
        fast, slow = (np.array([list(m.data) for m in sides[n]['commands']]) for n in ('fast', 'stock'))
        assert fast.shape == (TICKS, 7) and np.abs(fast).max() > 0.5      # the law was really commanding
        np.testing.assert_array_equal(fast, slow)
        assert wait_for(lambda: all(len(s['telemetry']) >= TICKS for s in sides.values()))
        tele_fast, tele_stock = (np.array([list(m.data) for m in sides[n]['telemetry']]) for n in ('fast', 'stock'))
        np.testing.assert_array_equal(tele_fast, tele_stock)
        assert [d.label for d in sides['fast']['telemetry'][0].layout.dim] == \
            [d.label for d in sides['stock']['telemetry'][0].layout.dim]
    finally:
        stock.kill()
        probe_stock.close()
