"""What a finished sweep shows: pass/fail and margin heatmaps over every pair of axes, and the
largest passing gain set as a controller parameter file."""
from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import numpy as np
import yaml

from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.experiment.sweep import Axis, Run


def _slug(text: str) -> str:
    return re.sub(r'[^A-Za-z0-9]+', '_', text).strip('_')


def axis_cells(axis: Axis, values: Sequence, bins: int) -> tuple[list[str], np.ndarray]:
    """Tick labels and the cell index of each value: one cell per grid value, `bins` equal bins
    (log-spaced for a log axis) over a range."""
    if axis.values is not None:
        index = {repr(v): i for i, v in enumerate(axis.values)}
        names = axis.labels or [f'{v:g}' if isinstance(v, float) else str(v) for v in axis.values]
        return list(names), np.array([index[repr(v)] for v in values])
    low, high = axis.range
    edges = np.geomspace(low, high, bins + 1) if axis.log else np.linspace(low, high, bins + 1)
    cells = np.clip(np.searchsorted(edges, np.asarray(values, dtype=float), side='right') - 1, 0, bins - 1)
    return [f'{0.5 * (a + b):.3g}' for a, b in itertools.pairwise(edges)], cells


def plot_heatmaps(axes: Sequence[Axis], runs: Sequence[Run], results: Mapping[str, Mapping], out: Path,
                  title: str, bins: int) -> list[Path]:
    """For each pair of axes: the fraction of passing runs per cell and the smallest margin per cell
    (over the other axes and the seeds; a crashed run fails and has no margin)."""
    figures = []
    for a, b in itertools.combinations(axes, 2):
        labels_a, cells_a = axis_cells(a, [r.params[a.key] for r in runs], bins)
        labels_b, cells_b = axis_cells(b, [r.params[b.key] for r in runs], bins)
        passed = np.zeros((len(labels_a), len(labels_b)))
        count = np.zeros_like(passed)
        margin = np.full_like(passed, np.nan)
        for run, ca, cb in zip(runs, cells_a, cells_b, strict=True):
            row = results.get(run.key)
            if row is None:
                continue
            count[ca, cb] += 1
            passed[ca, cb] += bool(row.get('passed'))
            m = row.get('margin')
            if m is not None and not math.isnan(m):
                margin[ca, cb] = m if np.isnan(margin[ca, cb]) else min(margin[ca, cb], m)
        with np.errstate(invalid='ignore'):
            fraction = passed / count
        fig, panels = plt.subplots(1, 2, figsize=(5.0 + 1.1 * len(labels_b) * 2, 1.6 + 0.5 * len(labels_a)),
                                   constrained_layout=True)
        fig.suptitle(title)
        for ax, data, name, vmin in ((panels[0], fraction, 'pass fraction', 0.0),
                                     (panels[1], margin, 'min margin', -1.0)):
            image = ax.imshow(np.clip(data, vmin, 1.0), origin='lower', cmap='RdYlGn', vmin=vmin, vmax=1.0,
                              aspect='auto')   # a margin below -1 (never settled: -inf) shows as -1
            for (r, c), value in np.ndenumerate(data):
                if not np.isnan(value):
                    ax.text(c, r, f'{value:.2f}', ha='center', va='center', fontsize=7)
            ax.set_xticks(range(len(labels_b)), labels_b, fontsize=7, rotation=45)
            ax.set_yticks(range(len(labels_a)), labels_a, fontsize=7)
            ax.set_xlabel(b.label)
            ax.set_ylabel(a.label)
            ax.set_title(name)
            fig.colorbar(image, ax=ax, shrink=0.8)
        path = out / f'heatmap_{_slug(a.key)}__{_slug(b.key)}.png'
        fig.savefig(path, dpi=100)
        plt.close(fig)
        figures.append(path)
    return figures


def best_gain_set(axes: Sequence[Axis], runs: Sequence[Run], results: Mapping[str, Mapping]) -> dict:
    """The largest gain set that passes every run it was tried in (over the other axes and seeds).

    A gain set is the values of the controller axes; its size is the sum over those axes of the
    value's rank among the axis's values, scaled to [0, 1] (larger gains rank higher); ties go to
    the larger smallest margin. Returns {'params', 'min_margin', 'run'} or {'reason'}.
    """
    gain_axes = [a for a in axes if a.is_gain]
    if not gain_axes:
        return {'reason': 'no controller axis in the sweep'}
    groups: dict[tuple, list[Run]] = {}
    for run in runs:
        groups.setdefault(tuple(repr(run.params[a.key]) for a in gain_axes), []).append(run)
    ranks = []
    for a in gain_axes:
        distinct = sorted({run.params[a.key] for run in runs})
        ranks.append({repr(v): k / max(len(distinct) - 1, 1) for k, v in enumerate(distinct)})
    best, best_score = None, None
    for key, members in groups.items():
        rows = [results.get(run.key) for run in members]
        if any(row is None or not row.get('passed') for row in rows):
            continue
        margins = [row['margin'] for row in rows if row.get('margin') is not None and not math.isnan(row['margin'])]
        score = (sum(rank[k] for rank, k in zip(ranks, key, strict=True)), min(margins, default=math.nan))
        if best_score is None or score > best_score:
            best, best_score = members[0], score
    if best is None:
        return {'reason': 'no gain set passed every run it was tried in'}
    return {'params': {a.key: best.params[a.key] for a in gain_axes}, 'min_margin': best_score[1], 'run': best}


def write_parameter_file(run: Run, path: Path, note: str) -> Path:
    """The run's controller parameters in the node's standard form, `sit_controller: ros__parameters:`."""
    from sit_controller.ros.parameters.declaration import ros_parameters_document  # rclpy: only when a file is written
    document = ros_parameters_document(CONTROLLER_NODE_NAME, run.scenario.controller_parameters)
    path.write_text(''.join(f'# {line}\n' for line in note.splitlines()) + yaml.safe_dump(document, sort_keys=False))
    return path
