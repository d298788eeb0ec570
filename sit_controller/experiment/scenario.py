"""Experiment scenarios: one YAML file names the controller parameters, the plant and the run.

    scenario:   {name, duration_s, tolerance, initial_offset_deg, seed, initial_q_rad,
                 initial_position_offset_m (task space: start with the frame this far (m, world) from
                 the position reference's start, by inverse kinematics from initial_q_rad or HOME_Q)}
    controller: {params_file: <ROS parameter file, relative to this file>, node_name, parameters: {...}}
    plant:      {gravity_compensation, command_delay_ticks (default 1), payload_mass_kg, payload_attach_time_s,
                 q_noise_std_rad, dq_noise_std_rad_s, suspended_load_mass_kg, cable_length_m,
                 friction_residual_fraction (default 1: the model file's friction, in process and over ROS),
                 wrench_pulses: [{start_s, duration_s, force_n, torque_nm}]}
`tolerance` is one number (every task, each in its own unit) or one per task of the stack:
{position_m, posture, joints_rad} (joint space: joints_rad). Every key is checked like a parameter
file: unknown keys (with the nearest known one), types, and the ranges of sim_bridge.params' tables
(the bridge's own); a ConfigError names the file, the key, the value and what is allowed.
The controller section reuses the controller node's parameter file, so a scenario runs the same
tuned gains in process and over ROS.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sim_bridge.params import PLANT_SETTING_RANGES, WRENCH_PULSE_RANGES
from sim_bridge.plant import COMMAND_DELAY_TICKS_RANGE
from sit_controller.core.config import ControllerConfig
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import CONTROLLER_NODE_NAME, flatten_parameters, read_node_parameters, read_yaml
from sit_controller.core.task_space import task_offset_start
from sit_controller.models import HOME_Q

_SECTIONS = ('scenario', 'controller', 'plant')
_SCENARIO_KEYS = ('name', 'duration_s', 'tolerance', 'initial_offset_deg', 'seed', 'initial_q_rad',
                  'initial_position_offset_m')
_CONTROLLER_KEYS = ('params_file', 'node_name', 'parameters')
_PLANT_KEYS = ('gravity_compensation', 'command_delay_ticks', *PLANT_SETTING_RANGES, 'wrench_pulses')
TOLERANCE_KEYS = {'position': 'position_m', 'posture': 'posture', 'joints': 'joints_rad'}   # task -> key
TOLERANCE_RANGE = (1e-9, 10.0)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario: run settings, controller parameters (flat) and plant settings.

    `tolerance` is one number or {task name: tolerance in the task's unit} (metrics.summarize)."""

    name: str
    duration_s: float
    tolerance: float | Mapping[str, float]
    initial_q_rad: np.ndarray
    seed: int
    controller_parameters: Mapping[str, Any]
    plant: Mapping[str, Any]
    source: str

    def controller_config(self) -> ControllerConfig:
        """The ControllerConfig of the scenario's controller parameters."""
        return ControllerConfig.from_parameters(self.controller_parameters)


def _check_keys(section: Mapping, allowed, where: str) -> None:
    """Refuse a key not in `allowed`, naming the nearest known one."""
    for name in section:
        if name not in allowed:
            close = difflib.get_close_matches(str(name), allowed, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ''
            raise ConfigError(f'{where}.{name}', section[name], f'a known key ({hint}known: {", ".join(allowed)})')


def _section(document: Mapping, key: str, allowed, source: str) -> dict:
    section = document.get(key, {}) or {}
    if not isinstance(section, Mapping):
        raise ConfigError(f'{source}: {key}', section, 'a mapping')
    if allowed is not None:
        _check_keys(section, allowed, f'{source}: {key}')
    return dict(section)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _number(section: Mapping, key: str, default: float | None, low: float, high: float, where: str) -> float:
    """section[key] (or the default) as a float in [low, high]."""
    value = section.get(key, default)
    if not _is_number(value) or not (low <= value <= high):
        raise ConfigError(f'{where}.{key}', value, f'a number in [{low}, {high}]')
    return float(value)


def _vector(section: Mapping, key: str, size: int, low: float, high: float, where: str) -> tuple[float, ...]:
    """section[key] as `size` numbers, each in [low, high]."""
    value = section[key]
    if not (isinstance(value, list) and len(value) == size and all(_is_number(v) and low <= v <= high
                                                                   for v in value)):
        raise ConfigError(f'{where}.{key}', value, f'{size} numbers, each in [{low}, {high}]')
    return tuple(float(v) for v in value)


def _tolerance(run: Mapping, task_names, where: str) -> float | dict[str, float]:
    """One tolerance for every task, or {task name: tolerance} from {position_m, posture, joints_rad}."""
    value = run.get('tolerance', 0.01)
    if not isinstance(value, Mapping):
        return _number(run, 'tolerance', 0.01, *TOLERANCE_RANGE, where)
    keys = {TOLERANCE_KEYS[name]: name for name in task_names}
    _check_keys(value, tuple(keys), f'{where}.tolerance')
    if set(value) != set(keys):
        raise ConfigError(f'{where}.tolerance', dict(value),
                          f'one number or a tolerance for every task of the stack ({", ".join(keys)})')
    return {name: _number(value, key, None, *TOLERANCE_RANGE, f'{where}.tolerance') for key, name in keys.items()}


def _wrench_pulses(value, duration_s: float, where: str) -> list[dict]:
    """The pulses as dicts with all four keys (start_s, duration_s, force_n, torque_nm)."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise ConfigError(where, value, 'a list of {start_s, duration_s, force_n, torque_nm}')
    pulses = []
    for i, pulse in enumerate(value):
        here = f'{where}[{i}]'
        if not isinstance(pulse, Mapping):
            raise ConfigError(here, pulse, 'a mapping {start_s, duration_s, force_n, torque_nm}')
        _check_keys(pulse, tuple(WRENCH_PULSE_RANGES), here)
        start_low, start_high = WRENCH_PULSE_RANGES['start_s']
        start_s = _number(pulse, 'start_s', None, start_low, min(start_high, duration_s), here)
        length_s = _number(pulse, 'duration_s', None, *WRENCH_PULSE_RANGES['duration_s'], here)
        vectors = {key: _vector(pulse, key, 3, *WRENCH_PULSE_RANGES[key], here) if key in pulse else (0.0,) * 3
                   for key in ('force_n', 'torque_nm')}
        pulses.append({'start_s': start_s, 'duration_s': length_s, **vectors})
    return pulses


def _plant(section: Mapping, duration_s: float, where: str) -> dict:
    """The plant settings, checked against sim_bridge.params.PLANT_SETTING_RANGES."""
    plant: dict[str, Any] = {}
    if 'gravity_compensation' in section:
        if not isinstance(section['gravity_compensation'], bool):
            raise ConfigError(f'{where}.gravity_compensation', section['gravity_compensation'], 'true or false')
        plant['gravity_compensation'] = section['gravity_compensation']
    if 'command_delay_ticks' in section:
        delay = section['command_delay_ticks']
        if isinstance(delay, bool) or not isinstance(delay, int) or delay not in COMMAND_DELAY_TICKS_RANGE:
            raise ConfigError(f'{where}.command_delay_ticks', delay,
                              f'an integer in [0, {COMMAND_DELAY_TICKS_RANGE[-1]}] (ticks from a command to the tick '
                              f'it acts on; default 1, as the forwarder gives)')
        plant['command_delay_ticks'] = delay
    for key, (low, high) in PLANT_SETTING_RANGES.items():
        if key in section:
            plant[key] = _number(section, key, None, low, high, where)
    if plant.get('payload_attach_time_s', 0.0) > duration_s:
        raise ConfigError(f'{where}.payload_attach_time_s', plant['payload_attach_time_s'],
                          f'a time inside the run [0, {duration_s}] s')
    if 'cable_length_m' in plant and 'suspended_load_mass_kg' not in plant:
        raise ConfigError(f'{where}.cable_length_m', plant['cable_length_m'],
                          'only with suspended_load_mass_kg (the cable carries that load)')
    if 'wrench_pulses' in section:
        plant['wrench_pulses'] = _wrench_pulses(section['wrench_pulses'], duration_s, f'{where}.wrench_pulses')
    return plant


def _controller_parameters(controller: Mapping, path: Path, source: str) -> dict[str, Any]:
    """The flat controller parameters: the params_file's sections for node_name (a name or '/ns/name', matched
    by rcl's rules: core.params_file), then the overrides."""
    where = f'{source}: controller'
    flat: dict[str, Any] = {}
    for key in ('params_file', 'node_name'):
        if key in controller and not (isinstance(controller[key], str) and controller[key]):
            raise ConfigError(f'{where}.{key}', controller[key], 'a non-empty string')
    if 'params_file' in controller:
        params_path = (path.parent / controller['params_file']).resolve()
        node_name = controller.get('node_name', CONTROLLER_NODE_NAME)
        flat.update(read_node_parameters(params_path, node_name))
    overrides = flatten_parameters(_section(controller, 'parameters', None, where))
    flat.update(overrides)
    try:
        ControllerConfig.from_parameters(flat)
    except ConfigError as err:
        origin = f'{where}.parameters' if err.field in overrides else f'{source}: controller.params_file'
        raise ConfigError(f'{origin}: {err.field}', err.value, err.allowed) from err
    return flat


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


def _initial_state(run: Mapping, config: ControllerConfig, where: str) -> np.ndarray:
    """q0 from initial_q_rad, or the reference start (HOME_Q) with initial_offset_deg (joint space) or
    initial_position_offset_m (task space)."""
    lim = config.limits
    task_space = config.parameters['task.space'] == 'task'
    if 'initial_offset_deg' in run and ('initial_q_rad' in run or task_space):
        raise ConfigError(f'{where}.initial_offset_deg', run['initial_offset_deg'],
                          'only in joint space without initial_q_rad (task space: initial_position_offset_m)')
    if 'initial_q_rad' in run:
        value = run['initial_q_rad']
        n = len(config.joint_names)
        if not (isinstance(value, list) and len(value) == n and all(_is_number(v) for v in value)):
            raise ConfigError(f'{where}.initial_q_rad', value, f'{n} joint angles (rad)')
        initial_q = np.array(value, dtype=float)
        outside = np.flatnonzero((initial_q < lim.q_min_rad) | (initial_q > lim.q_max_rad))
        if outside.size:
            i = int(outside[0])
            raise ConfigError(f'{where}.initial_q_rad', value,
                              f'angles inside the limits (joint {i + 1}: [{lim.q_min_rad[i]}, {lim.q_max_rad[i]}] rad)')
    elif task_space:
        initial_q = HOME_Q.copy()
    else:
        start = config.parameters['reference.start_rad']
        start = start if start.size else HOME_Q
        offset_rad = math.radians(_number(run, 'initial_offset_deg', 0.0, -90.0, 90.0, where))
        initial_q = initial_offset_state(start, offset_rad, lim.q_min_rad, lim.q_max_rad)
    if 'initial_position_offset_m' in run:
        offset_m = run['initial_position_offset_m']
        _vector(run, 'initial_position_offset_m', 3, -2.0, 2.0, where)
        initial_q = task_offset_start(config, initial_q, offset_m)
        outside = np.flatnonzero((initial_q < lim.q_min_rad) | (initial_q > lim.q_max_rad))
        if outside.size:
            raise ConfigError(f'{where}.initial_position_offset_m', offset_m,
                              f'an offset reachable inside the joint limits (joint {outside[0] + 1} would be '
                              f'at {initial_q[outside[0]]:.3f} rad)')
    return initial_q


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (errors name the file and the key)."""
    return scenario_from_document(read_yaml(path), path)


def scenario_from_document(document: Any, path: str | Path) -> Scenario:
    """Validate a parsed scenario document; `path` names it in errors and anchors a relative params_file."""
    path = Path(path)
    source = str(path)
    if not isinstance(document, Mapping):
        raise ConfigError(source, document, 'a mapping with scenario, controller and plant sections')
    _check_keys(document, _SECTIONS, source)
    run = _section(document, 'scenario', _SCENARIO_KEYS, source)
    controller = _section(document, 'controller', _CONTROLLER_KEYS, source)
    plant_section = _section(document, 'plant', _PLANT_KEYS, source)
    flat = _controller_parameters(controller, path, source)
    config = ControllerConfig.from_parameters(flat)

    where = f'{source}: scenario'
    name = run.get('name', path.stem)
    if not (isinstance(name, str) and name):
        raise ConfigError(f'{where}.name', name, 'a non-empty string')
    duration_s = _number(run, 'duration_s', 8.0, 0.01, 3600.0, where)
    task_names = config.parameters['task.stack'] if config.parameters['task.space'] == 'task' else ('joints',)
    tolerance = _tolerance(run, task_names, where)
    seed = run.get('seed', 0)
    if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**31):
        raise ConfigError(f'{where}.seed', seed, f'an integer in [0, {2**31 - 1}]')
    initial_q = _initial_state(run, config, where)
    plant = _plant(plant_section, duration_s, f'{source}: plant')
    return Scenario(name=name, duration_s=duration_s, tolerance=tolerance, initial_q_rad=initial_q, seed=seed,
                    controller_parameters=flat, plant=plant, source=source)
