"""The controller's per-tick telemetry as one flat float64 vector: the block layout, defined once.

Published by the controller node on `~/telemetry` (std_msgs/Float64MultiArray) every tick, read
back by the ROS experiment (to build a Recording) and by bag readers. The layout is a standard
std_msgs/MultiArrayLayout of a one-dimensional array: one dim with size = stride = SIZE, data_offset
0, and as its label the blocks in order, `name` or `name[width]` separated by spaces
(LAYOUT_LABEL: 't_s t_since_arming_s q[7] dq[7] ...'), so that a reader can locate a block from
the message alone. n = 7 (joints = task components). Flags are 0.0 / 1.0.

    t_s               stamp of the state the tick used (s, node clock / sim time)
    t_since_arming_s  t_s - arming instant (s): the generators' time
    q, dq             the state used (rad, rad/s)
    e, e_dot          task error and its rate
    eps, eps_dot      TBG-filtered error, eps = e - r(t)
    zeta              zeta = eps_dot + K eps
    x_ref             reference
    tau, u            unsaturated torque, command after clip + rate limit (Nm)
    zeta_norm, barrier_margin (omega - |zeta|), a_gain, xi_norm
    saturated_any, rate_limited_any, breach   this tick's flags
    breach_ticks      breach ticks since start (count)
    gain_capped       this tick's barrier coefficient was capped (flag; 0 for controllers without a cap)
    replans           the law's recovery episodes since start (count; NaN for controllers without one)
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from sit_controller.core.parameters import N_JOINTS

N = N_JOINTS
BLOCKS: tuple[tuple[str, int], ...] = (
    ('t_s', 1), ('t_since_arming_s', 1), ('q', N), ('dq', N), ('e', N), ('e_dot', N), ('eps', N),
    ('eps_dot', N), ('zeta', N), ('x_ref', N), ('tau', N), ('u', N), ('zeta_norm', 1),
    ('barrier_margin', 1), ('a_gain', 1), ('xi_norm', 1), ('saturated_any', 1), ('rate_limited_any', 1),
    ('breach', 1), ('breach_ticks', 1), ('gain_capped', 1), ('replans', 1),
)
SLICES: dict[str, slice] = {}
_offset = 0
for _name, _width in BLOCKS:
    SLICES[_name] = slice(_offset, _offset + _width)
    _offset += _width
SIZE = _offset
del _offset, _name, _width

# Recording series (sit_controller.experiment.recording) -> telemetry block
RECORDING_FIELDS = {'q': 'q', 'dq': 'dq', 'u': 'u', 'tau': 'tau', 'e': 'e', 'e_dot': 'e_dot',
                    'x_ref': 'x_ref', 'zeta_norm': 'zeta_norm', 'barrier_margin': 'barrier_margin',
                    'a_gain': 'a_gain', 'xi_norm': 'xi_norm', 'saturated': 'saturated_any',
                    'rate_limited': 'rate_limited_any', 'breach': 'breach'}
_FLAGS = ('saturated', 'rate_limited', 'breach')


LAYOUT_LABEL = ' '.join(name if width == 1 else f'{name}[{width}]' for name, width in BLOCKS)


def layout_dims() -> list[tuple[str, int, int]]:
    """(label, size, stride) of the one dimension of std_msgs/MultiArrayLayout.dim (stride = size:
    the number of elements from one index of this dimension to the next, times the inner sizes)."""
    return [(LAYOUT_LABEL, SIZE, SIZE)]


def blocks_of_label(label: str) -> tuple[tuple[str, int], ...]:
    """The (block, width) sequence a LAYOUT_LABEL-style label describes."""
    blocks = []
    for token in label.split():
        name, _, width = token.partition('[')
        blocks.append((name, int(width.rstrip(']')) if width else 1))
    return tuple(blocks)


_VECTOR_BLOCKS = ('q', 'dq', 'e', 'e_dot', 'eps', 'eps_dot', 'zeta', 'x_ref', 'tau', 'u')   # contiguous, in order
_VECTORS = slice(SLICES['q'].start, SLICES['u'].stop)
_TAIL = slice(SLICES['zeta_norm'].start, SIZE)
_NAN_BLOCK = np.full(N, math.nan)
assert all(SLICES[a].stop == SLICES[b].start for a, b in itertools.pairwise(_VECTOR_BLOCKS))
assert [name for name, _ in BLOCKS[BLOCKS.index(('zeta_norm', 1)):]] == [
    'zeta_norm', 'barrier_margin', 'a_gain', 'xi_norm', 'saturated_any', 'rate_limited_any', 'breach', 'breach_ticks',
    'gain_capped', 'replans']


def _vector(controller, name: str) -> np.ndarray:
    value = getattr(controller, name, None)
    return _NAN_BLOCK if value is None else value


def pack(controller, t_s: float, q: np.ndarray, dq: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Write one tick of the controller's telemetry attributes into out (SIZE,), in place.

    Works for any controller with the runner's interface; missing SIT internals become NaN.
    Three writes: the two times, the ten vector blocks (one concatenate), the ten scalars.
    """
    out[0] = t_s
    out[1] = t_s - controller.t_armed_s
    get = getattr
    np.concatenate((q, dq, *(_vector(controller, name) for name in ('e', 'e_dot', 'eps', 'eps_dot', 'zeta')),
                    controller.reference.x, controller.tau, controller.u), out=out[_VECTORS])
    constraints = get(controller, 'constraints', None)
    limiter = controller.limiter
    out[_TAIL] = (get(controller, 'zeta_norm', math.nan), get(controller, 'barrier_margin', math.nan),
                  get(controller, 'a_gain', math.nan),
                  constraints.xi_norm if constraints is not None else math.nan,
                  limiter.saturated_any, limiter.rate_limited_any, get(controller, 'in_breach', False),
                  get(controller, 'breach_ticks', 0), get(controller, 'gain_capped', False),
                  get(controller, 'replans', math.nan))
    return out


def unpack(data) -> dict[str, np.ndarray | float]:
    """One telemetry vector -> {block: array (width > 1) or float}."""
    data = np.asarray(data, dtype=float)
    if data.shape != (SIZE,):
        raise ValueError(f'telemetry has {data.size} values, the layout has {SIZE}')
    return {name: (data[SLICES[name]] if width > 1 else float(data[SLICES[name].start]))
            for name, width in BLOCKS}


def unpack_rows(rows) -> dict[str, np.ndarray]:
    """A (ticks, SIZE) stack of telemetry vectors -> {block: (ticks, width) or (ticks,) array}."""
    rows = np.asarray(rows, dtype=float).reshape(-1, SIZE)
    return {name: (rows[:, SLICES[name]] if width > 1 else rows[:, SLICES[name].start])
            for name, width in BLOCKS}


def recording_series(rows) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t_s since arming, series) in the layout of experiment.recording.Recording."""
    blocks = unpack_rows(rows)
    series = {field: blocks[block].copy() for field, block in RECORDING_FIELDS.items()}
    for flag in _FLAGS:
        series[flag] = series[flag] > 0.5
    return blocks['t_since_arming_s'].copy(), series


def arming_starts(t_since_arming_s) -> np.ndarray:
    """Indices of the ticks that start an arming: t_since_arming_s is 0 there or drops (a re-arm)."""
    t_since = np.asarray(t_since_arming_s, dtype=float)
    starts = (t_since == 0.0) | np.r_[True, np.diff(t_since) < 0.0]
    return np.flatnonzero(starts)
