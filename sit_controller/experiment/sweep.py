"""Sweep files: a base scenario, the axes to vary, and the verdict every run is judged by.

    sweep:     {name, base: <scenario file, relative to this file, or a list of them>, controller (default sit),
                sampling: grid | random | latin_hypercube | accepted_set, samples, seed, repeats, scaling_runs,
                heatmap_bins}
    overrides: {scenario: {...}, controller: {parameters: {...}}, plant: {...}}   merged into the base
    axes:      - {key: plant.payload_mass_kg, values: [0.0, 1.5, 3.0], label: 'payload [kg]'}
               - {key: controller.gains.rho, range: [2.0, 12.0], log: true}
    verdict:   {settle_by_s: T, max_err_after_T: tolerance, max_pos_violation_rad: 0.0, ...}

An axis key is `controller.<parameter>` (a number for an array parameter sets every element of the
base value; `controller.gains.K[2]` one element), `plant.<field>` or `scenario.<field>`, with list
indices and sub-fields where the value is nested (`plant.wrench_pulses[0].force_n[0]`). An axis has
`values` (a grid axis) or `range` [low, high] (a sampled axis: `samples` points drawn with `seed`,
uniformly at random or by Latin-hypercube, on a log scale with `log: true`). The runs are the
product of the grid axes, times the sample points, times `repeats` seeds (scenario.seed + 0, 1, ..).
With `sampling: accepted_set` there are no range axes: each of the `samples` runs per grid point draws its own
gain set from the whole accepted set on its worker (core.accepted_set.draw_accepted_gains, seeded by the sweep's
seed and the run's index), and the row records the drawn gains as `drawn.<parameter>`. With a list of bases the
runs are planned on each (the `base` column), the overrides and the axes applied to every one.
Every run's scenario is validated by the scenario loader before anything runs, so a bad value is
refused with one line naming the sweep file, the axis and the value (ConfigError).

The verdict holds the bounds a run must meet, on the summary keys of metrics.summarize (VERDICT_RULES).
A run passes when every bound holds (a value of None, e.g. never settled, fails). Its margin is
1 - max(value / bound) over the bounds > 0 (1: far inside every bound, 0: on one, < 0: past one);
bounds of 0 (no limit crossed) decide pass or fail only.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import SPECS
from sit_controller.core.params_file import read_yaml
from sit_controller.experiment.runner import CONTROLLER_FACTORIES
from sit_controller.experiment.scenario import Scenario, scenario_from_document

SWEEP_KEYS = {'name', 'base', 'controller', 'sampling', 'samples', 'seed', 'repeats', 'scaling_runs',
              'heatmap_bins'}
SAMPLINGS = ('grid', 'random', 'latin_hypercube', 'accepted_set')
AXIS_SECTIONS = ('controller', 'plant', 'scenario')
# verdict key -> (summary key, what the bound accepts besides a number >= 0, the run's value it names)
VERDICT_RULES = {
    'settle_by_s': ('settle_time_s', 'T', 'T_s'),
    'max_err_after_T': ('max_err_after_T', 'tolerance', 'tolerance'),
    'max_pos_violation_rad': ('max_pos_violation_rad', None, None),
    'max_vel_violation_rad_s': ('max_vel_violation_rad_s', None, None),
    'max_saturation_fraction_after_T': ('saturation_fraction_after_T', None, None),
    'max_rate_limited_fraction_after_T': ('rate_limited_fraction_after_T', None, None),
    'max_final_err': ('final_err', 'tolerance', 'tolerance'),
    'recover_within_s': ('recovered_within_s', 'T', 'T_s'),    # a run without a disturbance passes it
    'max_replans': ('replans', None, None),
}
BASE_AXIS_KEY = 'sweep.base'    # the run's base scenario, with a list of bases
DRAW_KEY = 'draw'               # the run's index in the accepted-set draws
_SEGMENT = re.compile(r'([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)')


@dataclasses.dataclass(frozen=True)
class Axis:
    """One swept key: grid `values` (structured ones, lists or mappings, named by `labels`), or a sampled `range`
    (log scale when `log`)."""

    key: str
    label: str
    values: tuple | None = None
    range: tuple[float, float] | None = None
    log: bool = False
    labels: tuple[str, ...] | None = None

    @property
    def section(self) -> str:
        """The scenario section the key names ('controller', 'plant', ...): its first dotted part."""
        return self.key.split('.', 1)[0]

    @property
    def is_gain(self) -> bool:
        """A controller parameter (what the best passing gain set is chosen over)."""
        return self.section == 'controller'


@dataclasses.dataclass(frozen=True)
class Run:
    """One point of the sweep: its axis values and seed, the validated scenario, and its key; `draw` (the
    sweep's seed, the run's index) when its gains are drawn from the accepted set on the worker."""

    params: dict[str, Any]
    seed: int
    scenario: Scenario
    key: str
    draw: tuple[int, int] | None = None


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Bounds on summary keys; `judge` gives (passed, margin, the binding or first failed rule)."""

    bounds: dict[str, float | str]

    def bound(self, rule: str, summary: Mapping) -> float:
        """The bound of a rule: its number, or the summary value it names (a string bound)."""
        value = self.bounds[rule]
        return float(summary[VERDICT_RULES[rule][2]]) if isinstance(value, str) else float(value)

    def judge(self, summary: Mapping) -> tuple[bool, float, str]:
        """Judge a summary: (passed, margin = 1 - max(value / bound), the first failed or the binding rule)."""
        failed, ratios = [], {}
        for rule in self.bounds:
            bound = self.bound(rule, summary)
            value = summary.get(VERDICT_RULES[rule][0])
            if rule == 'recover_within_s' and summary.get('disturbance_end_s') is None:
                continue                                   # nothing to recover from
            if value is None or value > bound:
                failed.append(rule)
            if bound > 0:
                ratios[rule] = math.inf if value is None else value / bound
        binding = max(ratios, key=ratios.get) if ratios else ''
        margin = 1.0 - ratios[binding] if ratios else math.nan
        return not failed, margin, failed[0] if failed else binding


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A validated sweep file: its runs (in plan order), axes, verdict and run settings."""

    name: str
    source: str
    controller: str
    axes: tuple[Axis, ...]
    runs: tuple[Run, ...]
    verdict: Verdict
    base: Scenario
    scaling_runs: int
    heatmap_bins: int

    @property
    def draws(self) -> bool:
        """Whether the runs draw their gains from the accepted set."""
        return any(run.draw is not None for run in self.runs)


def _integer(section: Mapping, key: str, default: int, low: int, high: int, where: str) -> int:
    value = section.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not (low <= value <= high):
        raise ConfigError(f'{where}.{key}', value, f'an integer in [{low}, {high}]')
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def deep_merge(base: Mapping, overrides: Mapping) -> dict:
    """base with overrides applied: mappings merged key by key, anything else replaced."""
    merged = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def parse_path(path: str) -> list[str | int] | None:
    """'wrench_pulses[0].force_n[2]' -> ['wrench_pulses', 0, 'force_n', 2] (None if malformed)."""
    tokens: list[str | int] = []
    for segment in path.split('.'):
        match = _SEGMENT.fullmatch(segment)
        if match is None:
            return None
        tokens.append(match.group(1))
        tokens.extend(int(i) for i in re.findall(r'\[(\d+)\]', match.group(2)))
    return tokens


def _set_path(document: dict, section: str, tokens: list, value: Any, where: str, key: str) -> None:
    """document[section][tokens...] = value; every container on the way must exist (lists: the index)."""
    node = document.setdefault(section, {})
    for i, token in enumerate(tokens):
        last = i == len(tokens) - 1
        if isinstance(token, int):
            if not isinstance(node, list) or token >= len(node):
                raise ConfigError(where, key, f'an index of an existing list in the base scenario ({section} '
                                  f'has {len(node) if isinstance(node, list) else "no list"} items there)')
        elif not isinstance(node, dict) or (not last and token not in node):
            raise ConfigError(where, key, f'a path to a field of the base scenario\'s {section} section')
        if last:
            node[token] = value
        else:
            node = node[token]


def apply_axis_value(document: dict, axis: Axis, value: Any, where: str) -> None:
    """Set one axis value in a resolved scenario document (controller parameters flat in
    controller.parameters, as resolve_document leaves them)."""
    section, path = axis.key.split('.', 1)
    if section == 'controller':     # a dotted parameter name, then at most an index
        match = re.fullmatch(r'([A-Za-z0-9_.]+)((?:\[\d+\])*)', path)
        tokens = None if match is None else [match.group(1)] + [int(i) for i in re.findall(r'\d+', match.group(2))]
    else:
        tokens = parse_path(path)
    if tokens is None:
        raise ConfigError(where, axis.key, f'{section}.<name>[index].<name>... '
                          '(e.g. plant.wrench_pulses[0].force_n[0])')
    if section != 'controller':
        if tokens == ['seed'] and section == 'scenario':
            raise ConfigError(where, axis.key, 'an axis other than scenario.seed (sweep.repeats varies the seed)')
        _set_path(document, section, tokens, value, where, axis.key)
        return
    name, *indices = tokens
    if name not in SPECS:
        close = difflib.get_close_matches(name, SPECS, n=1)
        raise ConfigError(where, axis.key, 'controller.<a controller parameter>' +
                          (f" (did you mean 'controller.{close[0]}'?)" if close else ''))
    spec = SPECS[name]
    parameters = document['controller']['parameters']
    if spec.kind.endswith('_array'):
        current = list(np.asarray(parameters.get(name, spec.default)).tolist())
        if len(indices) > 1 or (indices and indices[0] >= len(current)):
            raise ConfigError(where, axis.key, f'one index below {len(current)} of {name} = {current}')
        if indices:
            current[indices[0]] = value
            value = current
        elif not isinstance(value, (list, tuple)):
            value = [value] * max(len(current), 1)
    elif indices:
        raise ConfigError(where, axis.key, f'no index: {name} is a {spec.kind}')
    parameters[name] = value


def resolve_document(document: Mapping, base: Scenario) -> dict:
    """The scenario document with its controller section replaced by the flat parameters it resolves
    to (params_file read once, overrides applied), so that runs need no file access."""
    resolved = copy.deepcopy(dict(document))
    resolved['controller'] = {'parameters': {k: (v.tolist() if hasattr(v, 'tolist') else v)
                                             for k, v in base.controller_parameters.items()}}
    return resolved


def run_key(scenario: Scenario, controller: str) -> str:
    """sha1 of everything that determines the run (not the file it came from): the stored result's key."""
    content = dataclasses.asdict(scenario)
    content.pop('source')
    content['controller'] = controller

    def plain(value):
        return value.tolist() if hasattr(value, 'tolist') else repr(value)
    return hashlib.sha1(json.dumps(content, sort_keys=True, default=plain).encode()).hexdigest()


def _load_axis(raw: Any, where: str, sampled: bool) -> Axis:
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, 'a mapping {key, values} or {key, range, log}')
    for name in raw:
        if name not in ('key', 'values', 'labels', 'range', 'log', 'label'):
            raise ConfigError(f'{where}.{name}', raw[name], 'one of the keys key, values, labels, range, log, label')
    key = raw.get('key')
    if not isinstance(key, str) or key.split('.', 1)[0] not in AXIS_SECTIONS or '.' not in key:
        raise ConfigError(f'{where}.key', key, 'a key controller.<parameter>, plant.<field> or scenario.<field>')
    label = raw.get('label', key)
    if not isinstance(label, str):
        raise ConfigError(f'{where}.label', label, 'a string')
    if ('values' in raw) == ('range' in raw):
        raise ConfigError(where, dict(raw), 'exactly one of values (a grid axis) or range (a sampled axis)')
    if 'values' in raw:
        values = _grid_values(raw, where)
        return Axis(key=key, label=label, values=values, labels=_value_labels(raw, values, where))
    span, log = _sampled_range(raw, where, sampled)
    return Axis(key=key, label=label, range=span, log=log)


def _grid_values(raw: Mapping, where: str) -> tuple:
    """A grid axis's values: a non-empty list of distinct numbers, booleans or strings, all of one kind, or of
    lists or mappings (with labels)."""
    values = raw['values']
    if not isinstance(values, list) or not values or len(set(map(repr, values))) != len(values):
        raise ConfigError(f'{where}.values', values, 'a non-empty list of distinct values')
    kinds = {'number' if _is_number(v) else type(v).__name__ for v in values}
    structured = kinds <= {'list', 'dict'}
    if len(kinds) != 1 or not (structured or kinds <= {'number', 'bool', 'str'}):
        raise ConfigError(f'{where}.values', values, 'numbers, booleans or strings, all of one kind, or lists or '
                          'mappings (named by labels)')
    if structured and 'labels' not in raw:
        raise ConfigError(f'{where}.labels', None, 'a list of names, one per value (the values are lists or mappings)')
    if 'log' in raw:
        raise ConfigError(f'{where}.log', raw['log'], 'log only on a range axis')
    return tuple(values)


def _value_labels(raw: Mapping, values: tuple, where: str) -> tuple[str, ...] | None:
    """A grid axis's optional labels: distinct strings, one per value."""
    if 'labels' not in raw:
        return None
    labels = raw['labels']
    if (not isinstance(labels, list) or len(labels) != len(values) or not all(isinstance(x, str) for x in labels)
            or len(set(labels)) != len(labels)):
        raise ConfigError(f'{where}.labels', labels, f'{len(values)} distinct strings, one per value')
    return tuple(labels)


def _sampled_range(raw: Mapping, where: str, sampled: bool) -> tuple[tuple[float, float], bool]:
    """A sampled axis's ((low, high), log): low < high, low > 0 on a log scale, only with sampling."""
    span = raw['range']
    log = raw.get('log', False)
    if not isinstance(log, bool):
        raise ConfigError(f'{where}.log', log, 'true or false')
    if not (isinstance(span, list) and len(span) == 2 and all(map(_is_number, span)) and span[0] < span[1]
            and (not log or span[0] > 0)):
        raise ConfigError(f'{where}.range', span, '[low, high] with low < high' + (' and low > 0 (log)' if log else ''))
    if not sampled:
        raise ConfigError(f'{where}.range', span, "a range axis only with sweep.sampling random or latin_hypercube")
    return (float(span[0]), float(span[1])), log


def _load_verdict(raw: Any, where: str) -> Verdict:
    if not isinstance(raw, Mapping) or not raw:
        raise ConfigError(where, raw, f'a mapping of one or more bounds of {sorted(VERDICT_RULES)}')
    bounds = {}
    for rule, value in raw.items():
        if rule not in VERDICT_RULES:
            close = difflib.get_close_matches(str(rule), VERDICT_RULES, n=1)
            raise ConfigError(f'{where}.{rule}', value, f'one of the bounds {sorted(VERDICT_RULES)}' +
                              (f" (did you mean '{close[0]}'?)" if close else ''))
        word = VERDICT_RULES[rule][1]
        if not ((_is_number(value) and value >= 0) or (word is not None and value == word)):
            raise ConfigError(f'{where}.{rule}', value, 'a number >= 0' + (f" or '{word}'" if word else ''))
        bounds[rule] = value
    return Verdict(bounds=bounds)


def _sample_points(axes: list[Axis], sampling: str, samples: int, seed: int) -> list[tuple]:
    """`samples` points in the ranges of the sampled axes (unit cube mapped per axis, log or linear)."""
    if not axes:
        return [()]
    if sampling == 'latin_hypercube':
        unit = qmc.LatinHypercube(d=len(axes), seed=np.random.default_rng(seed)).random(samples)
    else:
        unit = np.random.default_rng(seed).random((samples, len(axes)))
    columns = []
    for j, axis in enumerate(axes):
        low, high = axis.range
        if axis.log:
            columns.append(np.exp(np.log(low) + unit[:, j] * (np.log(high) - np.log(low))))
        else:
            columns.append(low + unit[:, j] * (high - low))
    return [tuple(float(c[i]) for c in columns) for i in range(samples)]


@dataclasses.dataclass(frozen=True)
class _Settings:
    """The sweep section, validated."""

    name: str
    bases: tuple[str, ...]
    controller: str
    sampling: str
    samples: int
    seed: int
    repeats: int
    scaling_runs: int
    heatmap_bins: int

    @property
    def sampled(self) -> bool:
        """Whether range axes are sampled (random, latin_hypercube)."""
        return self.sampling in ('random', 'latin_hypercube')


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file and every run it describes (ConfigError names file and key)."""
    path = Path(path)
    source = str(path)
    document = _read_sections(path, source)
    settings = _load_settings(document.get('sweep') or {}, source, default_name=path.stem)
    overrides = document.get('overrides') or {}
    if not isinstance(overrides, Mapping):
        raise ConfigError(f'{source}: overrides', overrides, 'a mapping of scenario sections')
    axes = _load_axes(document.get('axes'), source, settings)
    verdict = _load_verdict(document.get('verdict'), f'{source}: verdict')
    runs: list[Run] = []
    bases = []
    for name in settings.bases:
        base_path = (path.parent / name).resolve()
        merged = deep_merge(read_yaml(base_path), overrides)
        base = _scenario(merged, base_path, f'{source}: overrides on {name}')
        resolved = resolve_document(merged, base)
        for i, axis in enumerate(axes):
            _probe_axis(axis, i, resolved, base_path, source)
        for rule in ('max_err_after_T', 'max_final_err'):
            if verdict.bounds.get(rule) == 'tolerance' and isinstance(base.tolerance, Mapping):
                raise ConfigError(f'{source}: verdict.{rule}', 'tolerance',
                                  f'a number (the base scenario {name} has one tolerance per task)')
        label = {BASE_AXIS_KEY: name} if len(settings.bases) > 1 else {}
        runs += _plan_runs(axes, settings, resolved, base, base_path, source, label, len(runs))
        bases.append(base)
    if len(settings.bases) > 1:
        axes = [Axis(key=BASE_AXIS_KEY, label='base scenario', values=settings.bases), *axes]
    return Sweep(name=settings.name, source=source, controller=settings.controller, axes=tuple(axes),
                 runs=tuple(runs), verdict=verdict, base=bases[0], scaling_runs=settings.scaling_runs,
                 heatmap_bins=settings.heatmap_bins)


def _read_sections(path: Path, source: str) -> Mapping:
    """The sweep file: a mapping of the sections sweep, overrides, axes and verdict."""
    document = read_yaml(path)
    if not isinstance(document, Mapping):
        raise ConfigError(source, document, 'a mapping with sweep, overrides, axes and verdict sections')
    for key in document:
        if key not in ('sweep', 'overrides', 'axes', 'verdict'):
            raise ConfigError(f'{source}: {key}', document[key], 'one of the sections sweep, overrides, axes, verdict')
    return document


def _load_settings(settings: Any, source: str, default_name: str) -> _Settings:
    """The sweep section: its keys SWEEP_KEYS, each in its allowed range (name: default_name if absent)."""
    if not isinstance(settings, Mapping):
        raise ConfigError(f'{source}: sweep', settings, 'a mapping')
    for key in settings:
        if key not in SWEEP_KEYS:
            raise ConfigError(f'{source}: sweep.{key}', settings[key], f'one of the keys {sorted(SWEEP_KEYS)}')
    where = f'{source}: sweep'
    bases = settings.get('base')
    bases = [bases] if isinstance(bases, str) else bases
    if not isinstance(bases, list) or not bases or not all(isinstance(b, str) for b in bases):
        raise ConfigError(f'{where}.base', settings.get('base'), 'a scenario file, relative to this file, or a '
                          'non-empty list of them')
    controller = settings.get('controller', 'sit')
    if controller not in CONTROLLER_FACTORIES:
        raise ConfigError(f'{where}.controller', controller, f'one of {sorted(CONTROLLER_FACTORIES)}')
    sampling = settings.get('sampling', 'grid')
    if sampling not in SAMPLINGS:
        raise ConfigError(f'{where}.sampling', sampling, f'one of {", ".join(SAMPLINGS)}')
    sampled = sampling != 'grid'
    samples = _integer(settings, 'samples', 0, 1 if sampled else 0, 1_000_000, where)
    if not sampled and samples:
        raise ConfigError(f'{where}.samples', samples, '0 or absent with sampling grid (samples are drawn '
                          'for range axes)')
    return _Settings(name=str(settings.get('name', default_name)), bases=tuple(bases), controller=controller,
                     sampling=sampling, samples=samples,
                     seed=_integer(settings, 'seed', 0, 0, 2**31 - 1, where),
                     repeats=_integer(settings, 'repeats', 1, 1, 10_000, where),
                     scaling_runs=_integer(settings, 'scaling_runs', 8, 0, 10_000, where),
                     heatmap_bins=_integer(settings, 'heatmap_bins', 8, 2, 100, where))


def _load_axes(raw_axes: Any, source: str, settings: _Settings) -> list[Axis]:
    """The axes section: a non-empty list of axes, no key swept twice, a range axis if sampled."""
    if not isinstance(raw_axes, list) or not raw_axes:
        raise ConfigError(f'{source}: axes', raw_axes, 'a non-empty list of axes {key, values | range}')
    axes = [_load_axis(raw, f'{source}: axes[{i}]', settings.sampled) for i, raw in enumerate(raw_axes)]
    keys = [axis.key for axis in axes]
    for i, key in enumerate(keys):
        if key in keys[:i]:
            raise ConfigError(f'{source}: axes[{i}].key', key, 'a key not swept by another axis')
    if settings.sampled and not any(a.range is not None for a in axes):
        raise ConfigError(f'{source}: sweep.sampling', settings.sampling, 'grid, as no axis has a range')
    return axes


def _probe_axis(axis: Axis, i: int, resolved: dict, base_path: Path, source: str) -> None:
    """Each value (or range end) of axis i alone on the base: a bad one is refused naming the axis and value."""
    probe = axis.values if axis.values is not None else axis.range
    for j, value in enumerate(probe):
        at = f'{source}: axes[{i}].{"values" if axis.values is not None else "range"}[{j}]'
        trial = copy.deepcopy(resolved)
        apply_axis_value(trial, axis, value, f'{source}: axes[{i}].key')
        _scenario(trial, base_path, f'{at} ({axis.key} = {value!r})')


def _plan_runs(axes: list[Axis], settings: _Settings, resolved: dict, base: Scenario, base_path: Path,
               source: str, label: dict, first_index: int) -> list[Run]:
    """The product of the grid axes' values, times the sample points (or, sampling accepted_set, `samples` gain
    draws, each its own index from first_index on), times the repeats' seeds; each run's scenario validated."""
    grid_axes = [a for a in axes if a.values is not None]
    range_axes = [a for a in axes if a.range is not None]
    draws = settings.sampling == 'accepted_set'
    points = [()] * settings.samples if draws else _sample_points(range_axes, settings.sampling, settings.samples,
                                                                  settings.seed)
    runs: list[Run] = []
    for grid_values in itertools.product(*(a.values for a in grid_axes)):
        for point in points:
            for repeat in range(settings.repeats):
                params = dict(zip([a.key for a in grid_axes], grid_values, strict=True))
                params.update(zip([a.key for a in range_axes], point, strict=True))
                params = {**label, **{a.key: params[a.key] for a in axes}}        # in the file's axis order
                trial = copy.deepcopy(resolved)
                for axis in axes:
                    apply_axis_value(trial, axis, params[axis.key], f'{source}: axes')
                trial.setdefault('scenario', {})['seed'] = base.seed + repeat
                scenario = _scenario(trial, base_path, f'{source}: run {params} seed {base.seed + repeat}')
                key, draw = run_key(scenario, settings.controller), None
                if draws:
                    draw = (settings.seed, first_index + len(runs))
                    params[DRAW_KEY] = draw[1]
                    key = hashlib.sha1(f'{key} accepted_set {draw}'.encode()).hexdigest()
                runs.append(Run(params=params, seed=base.seed + repeat, scenario=scenario, key=key, draw=draw))
    return runs


def _scenario(document: Mapping, base_path: Path, where: str) -> Scenario:
    """scenario_from_document, its ConfigError re-worded to say where in the sweep file the value came from."""
    try:
        return scenario_from_document(document, base_path)
    except ConfigError as err:
        raise ConfigError(f'{where} -> {err.field}', err.value, err.allowed) from err
