"""The validated controller configuration: Gains, Limits and ControllerConfig.

`ControllerConfig.from_parameters` turns a flat {name: value} mapping (dotted ROS 2 names of the
table `core.parameters.PARAMETERS`) into a typed, validated configuration and raises `ConfigError`
naming the field, the value and what is allowed; the gain bounds it applies are `core.gain_bounds`.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from sit_controller.core.gain_bounds import check_admissible_gains, sampled_gain_max
from sit_controller.core.input_bounds import check_disturbance_authority, check_input_feasibility
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import N_JOINTS, SPECS, TASK_SIZES, coerced_parameters


@dataclasses.dataclass(frozen=True)
class Gains:
    """Gains of the law (9) and the constraint law (8)."""

    K: np.ndarray
    rho: float
    omega: float
    alpha: float
    beta: float
    joint_scale: np.ndarray
    min_margin_fraction: float
    kappa: np.ndarray
    margin_c: float


@dataclasses.dataclass(frozen=True)
class Limits:
    """Joint state and input limits enforced by the controller."""

    q_min_rad: np.ndarray
    q_max_rad: np.ndarray
    dq_max_rad_s: np.ndarray
    tau_max_nm: np.ndarray
    dtau_max_nm_s: np.ndarray


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """A validated controller configuration; `parameters` is the flat dotted-name view."""

    parameters: Mapping[str, Any]
    joint_names: tuple[str, ...]
    control_period_s: float
    gains: Gains
    limits: Limits
    horizons_s: np.ndarray

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any] | None = None) -> ControllerConfig:
        """Validate flat dotted-name values (missing ones take their defaults)."""
        values = dict(values or {})
        unknown = sorted(set(values) - set(SPECS))
        if unknown:
            name = unknown[0]
            close = difflib.get_close_matches(name, SPECS, n=1)
            hint = f"did you mean '{close[0]}'?" if close else 'see docs/parameters.md'
            raise ConfigError(name, values[name], f'a known parameter name ({hint})')
        p = coerced_parameters(values)
        _check_consistency(p)
        gains = Gains(K=p['gains.K'], rho=p['gains.rho'], omega=p['gains.omega'], alpha=p['gains.alpha'],
                      beta=p['gains.beta'], joint_scale=p['gains.joint_scale'],
                      min_margin_fraction=p['barrier.min_margin_fraction'], kappa=p['constraints.kappa'],
                      margin_c=p['constraints.margin_c'])
        limits = Limits(q_min_rad=p['limits.q_min_rad'], q_max_rad=p['limits.q_max_rad'],
                        dq_max_rad_s=p['limits.dq_max_rad_s'], tau_max_nm=p['limits.tau_max_nm'],
                        dtau_max_nm_s=p['limits.dtau_max_nm_s'])
        return cls(parameters=p, joint_names=p['joint_names'], control_period_s=p['control_period_s'],
                   gains=gains, limits=limits, horizons_s=p['tbg.T_s'])

    def with_changes(self, changes: Mapping[str, Any]) -> ControllerConfig:
        """A new validated config with some parameters changed; this one is left untouched."""
        merged = dict(self.parameters)
        merged.update(changes)
        return ControllerConfig.from_parameters(merged)

    def reference_limits(self) -> Limits:
        """The limits a reference must keep (Assumption 2 with a margin the tracking can honour): the position
        limits moved inwards by constraints.reference_margin_rad."""
        margin = self.parameters['constraints.reference_margin_rad']
        return dataclasses.replace(self.limits, q_min_rad=self.limits.q_min_rad + margin,
                                   q_max_rad=self.limits.q_max_rad - margin)

    def coefficient_max(self) -> float:
        """c_max: the largest coefficient c = rho (gamma + |D| |xi|) / (omega - |zeta|) of the law (9) the
        sampled loop stays stable with (gain_bounds.sampled_gain_max; docs/theory.md, admissible gains)."""
        return sampled_gain_max(self.parameters)

    def theorem_error_bound(self) -> float:
        """Theorem 1: eps = sqrt((omega / K_min)^2 + omega^2 (1 + K_max / K_min)^2)."""
        k_min, k_max, omega = float(self.gains.K.min()), float(self.gains.K.max()), self.gains.omega
        return math.sqrt((omega / k_min) ** 2 + omega**2 * (1.0 + k_max / k_min) ** 2)


def _check_consistency(p: Mapping[str, Any]) -> None:
    q_min, q_max = p['limits.q_min_rad'], p['limits.q_max_rad']
    for i in np.flatnonzero(q_min >= q_max).tolist():
        raise ConfigError(f'limits.q_min_rad[{i}]', float(q_min[i]),
                          f'a value below limits.q_max_rad[{i}] = {q_max[i]}')
    check_admissible_gains(p)
    check_input_feasibility(p)
    check_disturbance_authority(p)
    if len(set(p['joint_names'])) != len(p['joint_names']):
        raise ConfigError('joint_names', list(p['joint_names']), 'distinct names')
    if p['task.space'] == 'task':
        _check_task_stack(p)
    margin = p['constraints.reference_margin_rad']
    for name in ('reference.start_rad', 'reference.goal_rad'):
        ref = p[name]
        if ref.size and (np.any(ref < q_min + margin) or np.any(ref > q_max - margin)):
            i = int(np.flatnonzero((ref < q_min + margin) | (ref > q_max - margin))[0])
            raise ConfigError(f'{name}[{i}]', float(ref[i]),
                              f'a value inside [limits.q_min_rad + m, limits.q_max_rad - m] = '
                              f'[{q_min[i] + margin:.4f}, {q_max[i] - margin:.4f}] '
                              f'(m = constraints.reference_margin_rad = {margin})')


def _check_task_stack(p: Mapping[str, Any]) -> None:
    stack, subset = p['task.stack'], p['task.joint_subset']
    if len(set(stack)) != len(stack):
        raise ConfigError('task.stack', list(stack), 'distinct task types')
    if len(set(subset)) != len(subset):
        raise ConfigError('task.joint_subset', list(subset), 'distinct joint numbers')
    sizes = [len(subset) if (size := TASK_SIZES[name]) is None else size for name in stack]
    if sum(sizes) != N_JOINTS:
        raise ConfigError('task.stack', list(stack), f'task sizes summing to {N_JOINTS} (now {sizes}; '
                          'position 3, posture 2, joints len(task.joint_subset))')
    if 'joints' in stack:
        for name in ('reference.joints.start_rad', 'reference.joints.goal_rad', 'reference.joints.amplitude_rad'):
            allowed = (0, 1, len(subset)) if name.endswith('amplitude_rad') else (0, len(subset))
            if p[name].size not in allowed:
                raise ConfigError(name, p[name].tolist(), f'an array of length {" or ".join(map(str, allowed))} '
                                  f'(task.joint_subset = {list(subset)})')
