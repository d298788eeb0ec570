"""Closed loop in one process: the control core against the MuJoCo plant, tick by tick."""
from __future__ import annotations

import functools
import time

import numpy as np

from sim_bridge.model import build_model
from sim_bridge.plant import Fr3Plant, WrenchPulse
from sit_controller.core.baselines import BASELINES
from sit_controller.core.law import SitController
from sit_controller.experiment.metrics import disturbance_end_s
from sit_controller.experiment.recording import Recording, RecordingBuffer, cable_summary, recording_for
from sit_controller.experiment.scenario import Scenario

CONTROLLER_FACTORIES = {'sit': SitController, **BASELINES}
TASK_SPACE_ONLY = ('osc',)   # baselines that need a task stack (task.space = task)


def applicable_controllers(scenario: Scenario) -> list[str]:
    """The controllers that can run the scenario: all in task space, all but TASK_SPACE_ONLY in joint space."""
    task_space = scenario.controller_parameters.get('task.space', 'joint') == 'task'
    return [name for name in CONTROLLER_FACTORIES if task_space or name not in TASK_SPACE_ONLY]


@functools.lru_cache(maxsize=8)
def cached_model(suspended_load_mass_kg: float | None = None, cable_length_m: float = 0.3):
    """build_model, compiled once per process and argument set (Fr3Plant works on its own copy)."""
    return build_model(suspended_load_mass_kg, cable_length_m)


def build_plant(scenario: Scenario) -> Fr3Plant:
    """The plant a scenario describes, reset to its initial state."""
    p = dict(scenario.plant)
    model = cached_model(p.pop('suspended_load_mass_kg', None), p.pop('cable_length_m', 0.3))
    pulses = [WrenchPulse(**pulse) for pulse in p.pop('wrench_pulses', []) or []]
    plant = Fr3Plant(model=model, seed=scenario.seed, wrench_pulses=pulses, **p)
    plant.reset(scenario.initial_q_rad)
    return plant


def run_in_process(scenario: Scenario, controller_name: str = 'sit') -> tuple[Recording, float]:
    """Run the scenario; returns the recording (t = 0 at arming) and the wall time (s)."""
    config = scenario.controller_config()
    controller = CONTROLLER_FACTORIES[controller_name](config)
    plant = build_plant(scenario)
    ticks = round(scenario.duration_s / plant.dt_s)
    buffer = RecordingBuffer(ticks, len(config.joint_names))
    tension_n = np.zeros(ticks) if 'suspended_load_mass_kg' in scenario.plant else None
    started = time.perf_counter()
    for k in range(ticks):
        t_s, q, dq, _ = plant.observe()
        if k == 0:
            controller.arm(t_s, q, dq)
        u = controller.step(t_s, q, dq)
        buffer.record(t_s - controller.t_armed_s, q, dq, controller)
        if tension_n is not None:
            tension_n[k] = plant.cable_tension_n()
        plant.step(u)
    wall_time_s = time.perf_counter() - started
    recording = recording_for(config, *buffer.trimmed())
    recording.extras.update(disturbance_end_s=disturbance_end_s(scenario.plant),
                            replans=getattr(controller, 'replans', None),
                            command_delay_ticks=plant.command_delay_ticks,
                            friction_residual_fraction=plant.friction_residual_fraction)
    if tension_n is not None:
        recording.series['cable_tension_n'] = tension_n
        recording.extras.update(cable_summary(recording.t_s, tension_n))
    return recording, wall_time_s
