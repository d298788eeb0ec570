"""Re-arming starts the reference from the present posture (issue 13 point 6): after the arm
reached the goal of its quintic and stalled 100 ms (the plant holding the last command, as the
forwarder does), a re-arming keeps it at the goal; re-arming from the configured start replays the
path (the defect: the arm moves back toward the start and returns). In process, MuJoCo plant."""

import numpy as np

from sit_controller.core.config import ControllerConfig
from sit_controller.core.controller import start_at
from sit_controller.core.law import SitController
from sit_controller.core.references import QuinticJointReference, SineReference, StackedReference
from sit_controller.experiment.runner import build_plant
from sit_controller.experiment.scenario import load_scenario
from sit_controller.paths import config_dir

START = [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
GOAL = [0.2, -0.6, -0.2, -2.1, 0.2, 1.7, 0.9]


def rearmed_motion(from_present: bool) -> tuple[float, float]:
    """(max |q - q_rearm| after the re-arming, max over time of the move toward the start)."""
    scenario = load_scenario(config_dir() / 'experiments' / 'joint_space.yaml')
    parameters = dict(scenario.controller_config().parameters)
    parameters.update({'reference.start_rad': np.array(START), 'reference.goal_rad': np.array(GOAL),
                       'reference.duration_s': 1.0, 'tbg.T_s': np.array([0.5])})
    controller = SitController(ControllerConfig.from_parameters(parameters))
    plant = build_plant(scenario)
    u = np.zeros(7)
    for k in range(2000):                                  # to the goal (quintic 1 s) and settled
        t_s, q, dq, _ = plant.observe()
        if k == 0:
            controller.arm(t_s, q, dq)
        u = controller.step(t_s, q, dq)
        plant.step(u)
    for _ in range(100):                                   # 100 ms stall: the last command held
        plant.step(u)
    t_s, q, dq, _ = plant.observe()
    q_rearm = q.copy()
    assert np.max(np.abs(q_rearm - GOAL)) < 0.01           # it was at the goal
    controller.disarm()
    controller.arm(t_s, q, dq, from_present=from_present)
    toward_start, moved = 0.0, 0.0
    direction = (np.array(START) - q_rearm) / np.linalg.norm(np.array(START) - q_rearm)
    for _ in range(1500):
        t_s, q, dq, _ = plant.observe()
        plant.step(controller.step(t_s, q, dq))
        moved = max(moved, float(np.max(np.abs(q - q_rearm))))
        toward_start = max(toward_start, float((q - q_rearm) @ direction))
    return moved, toward_start


def test_rearming_from_the_present_posture_stays_at_the_goal():
    moved, toward_start = rearmed_motion(from_present=True)
    assert moved < 0.005 and toward_start < 0.005, (moved, toward_start)


def test_rearming_from_the_configured_start_replays_the_path():
    moved, toward_start = rearmed_motion(from_present=False)
    assert toward_start > 0.02, (moved, toward_start)      # the defect this option removes


def test_start_at_moves_the_start_of_point_to_point_parts_only():
    quintic = QuinticJointReference([0.0, 0.0], [1.0, 2.0], 1.0, 2)
    sine = SineReference([5.0], 0.1, 2.0, 1)
    stacked = StackedReference([quintic, sine], (2, 1))
    stacked.arm(np.array([9.0, 9.0, 9.0]))
    start_at(stacked, np.array([0.5, 0.5, 7.0]))
    assert list(quintic.start) == [0.5, 0.5] and list(quintic.start + quintic.delta) == [1.0, 2.0]
    assert list(sine.start) == [5.0]                        # a periodic path keeps its centre
    stacked.evaluate(0.0)
    assert list(stacked.x[:2]) == [0.5, 0.5]
