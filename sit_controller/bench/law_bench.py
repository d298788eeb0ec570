"""Time the control core's step() on the states of a real closed-loop run (plant not timed)."""
from __future__ import annotations

import gc
import time
from pathlib import Path

import numpy as np

from sit_controller.experiment.runner import CONTROLLER_FACTORIES, build_plant
from sit_controller.experiment.scenario import load_scenario
from sit_controller.stats import percentile_summary


def time_law_steps(scenario_path: Path, ticks: int = 5000, controller_name: str = 'sit') -> dict:
    """Run the scenario in process for `ticks` ticks and time each controller.step (us)."""
    scenario = load_scenario(scenario_path)
    controller = CONTROLLER_FACTORIES[controller_name](scenario.controller_config())
    plant = build_plant(scenario)
    samples_ns = np.zeros(ticks, dtype=np.int64)
    clock = time.perf_counter_ns
    gc.disable()                      # a GC pause is not the law's cost; the node runs with gc tuned too
    try:
        for k in range(ticks):
            t_s, q, dq, _ = plant.observe()
            if k == 0:
                controller.arm(t_s, q, dq)
            started = clock()
            u = controller.step(t_s, q, dq)
            samples_ns[k] = clock() - started
            plant.step(u)
    finally:
        gc.enable()
    return percentile_summary(samples_ns[1:] / 1e3)
