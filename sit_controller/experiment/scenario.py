"""Experiment scenarios: one YAML file names the controller parameters, the plant and the run.

    scenario:   {name, duration_s, tolerance, initial_offset_deg, seed, initial_q_rad,
                 initial_position_offset_m (task space: start with the frame this far (m, world) from
                 the position reference's start, by inverse kinematics from initial_q_rad or HOME_Q)}
    controller: {params_file: <ROS parameter file, relative to this file>, node_name, parameters: {...}}
    plant:      {gravity_compensation, payload_mass_kg, payload_attach_time_s, q_noise_std_rad,
                 dq_noise_std_rad_s, wrench_pulses: [{start_s, duration_s, force_n, torque_nm}]}
The controller section reuses the controller node's parameter file, so a scenario runs the same
tuned gains in process and over ROS.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sit_controller.core.config import (
    CONTROLLER_NODE_NAME, ConfigError, ControllerConfig, flatten_parameters, read_yaml, ros_parameters_from_yaml)
from sit_controller.core.task_space import task_offset_start
from sit_controller.models import HOME_Q

_SCENARIO_KEYS = {'name', 'duration_s', 'tolerance', 'initial_offset_deg', 'seed', 'initial_q_rad',
                  'initial_position_offset_m'}
_PLANT_KEYS = {'gravity_compensation', 'payload_mass_kg', 'payload_attach_time_s', 'q_noise_std_rad',
               'dq_noise_std_rad_s', 'wrench_pulses', 'suspended_load_mass_kg', 'cable_length_m'}


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario: run settings, controller parameters (flat) and plant settings."""

    name: str
    duration_s: float
    tolerance: float
    initial_q_rad: np.ndarray
    seed: int
    controller_parameters: Mapping[str, Any]
    plant: Mapping[str, Any]
    source: str

    def controller_config(self) -> ControllerConfig:
        return ControllerConfig.from_parameters(self.controller_parameters)


def _section(document: Mapping, key: str, allowed: set[str] | None, source: str) -> dict:
    section = document.get(key, {}) or {}
    if not isinstance(section, Mapping):
        raise ConfigError(f'{source}: {key}', section, 'a mapping')
    if allowed is not None:
        for name in section:
            if name not in allowed:
                raise ConfigError(f'{source}: {key}.{name}', section[name],
                                  f'one of the keys {sorted(allowed)}')
    return dict(section)


def _number(section: Mapping, key: str, default: float, low: float, high: float, where: str) -> float:
    value = section.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (low <= value <= high):
        raise ConfigError(f'{where}.{key}', value, f'a number in [{low}, {high}]')
    return float(value)


def initial_offset_state(reference_start_rad: np.ndarray, offset_rad: float, q_min_rad: np.ndarray,
                         q_max_rad: np.ndarray, clearance_rad: float = 0.1) -> np.ndarray:
    """q0 = start + s_i offset with s_i = +1 unless that leaves [q_min + m, q_max - m], then -1."""
    plus = reference_start_rad + offset_rad
    inside = (plus >= q_min_rad + clearance_rad) & (plus <= q_max_rad - clearance_rad)
    q0 = np.where(inside, plus, reference_start_rad - offset_rad)
    bad = np.flatnonzero((q0 < q_min_rad + clearance_rad) | (q0 > q_max_rad - clearance_rad))
    if bad.size:
        raise ConfigError('scenario.initial_offset_deg', math.degrees(offset_rad),
                          f'an offset that keeps joint {bad[0] + 1} inside its limits with either sign')
    return q0


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (errors name the file and the key)."""
    return scenario_from_document(read_yaml(path), path)


def scenario_from_document(document: Any, path: str | Path) -> Scenario:
    """Validate a parsed scenario document; `path` names it in errors and anchors a relative params_file."""
    path = Path(path)
    source = str(path)
    if not isinstance(document, Mapping):
        raise ConfigError(source, document, 'a mapping with scenario, controller and plant sections')
    for key in document:
        if key not in ('scenario', 'controller', 'plant'):
            raise ConfigError(f'{source}: {key}', document[key], 'one of the sections scenario, controller, plant')
    run = _section(document, 'scenario', _SCENARIO_KEYS, source)
    controller = _section(document, 'controller', {'params_file', 'node_name', 'parameters'}, source)
    plant = _section(document, 'plant', _PLANT_KEYS, source)

    flat: dict[str, Any] = {}
    if 'params_file' in controller:
        params_path = (path.parent / controller['params_file']).resolve()
        node_name = controller.get('node_name', CONTROLLER_NODE_NAME)
        flat.update(ros_parameters_from_yaml(read_yaml(params_path), node_name, str(params_path)))
    flat.update(flatten_parameters(_section(controller, 'parameters', None, source)))
    config = ControllerConfig.from_parameters(flat)

    where = f'{source}: scenario'
    duration_s = _number(run, 'duration_s', 8.0, 0.01, 3600.0, where)
    tolerance = _number(run, 'tolerance', 0.01, 1e-9, 10.0, where)
    seed = int(_number(run, 'seed', 0, 0, 2**31 - 1, where))
    if 'initial_q_rad' in run:
        initial_q = np.array(run['initial_q_rad'], dtype=float)
        if initial_q.shape != (len(config.joint_names),):
            raise ConfigError(f'{where}.initial_q_rad', run['initial_q_rad'], '7 joint angles (rad)')
    elif config.parameters['task.space'] == 'task':
        initial_q = HOME_Q.copy()
    else:
        start = config.parameters['reference.start_rad']
        start = start if start.size else HOME_Q
        offset_rad = math.radians(_number(run, 'initial_offset_deg', 0.0, -90.0, 90.0, where))
        initial_q = initial_offset_state(start, offset_rad, config.limits.q_min_rad, config.limits.q_max_rad)
    if 'initial_position_offset_m' in run:
        offset_m = run['initial_position_offset_m']
        if not (isinstance(offset_m, list) and len(offset_m) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in offset_m)):
            raise ConfigError(f'{where}.initial_position_offset_m', offset_m, '3 numbers (m, world frame)')
        initial_q = task_offset_start(config, initial_q, offset_m)
        lim = config.limits
        outside = np.flatnonzero((initial_q < lim.q_min_rad) | (initial_q > lim.q_max_rad))
        if outside.size:
            raise ConfigError(f'{where}.initial_position_offset_m', offset_m,
                              f'an offset reachable inside the joint limits (joint {outside[0] + 1} would be '
                              f'at {initial_q[outside[0]]:.3f} rad)')
    return Scenario(name=str(run.get('name', path.stem)), duration_s=duration_s, tolerance=tolerance,
                    initial_q_rad=initial_q, seed=seed, controller_parameters=flat, plant=plant,
                    source=source)
