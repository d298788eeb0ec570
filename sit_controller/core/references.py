"""Reference trajectories x_r(t), x_r_dot(t), x_r_ddot(t), preallocated and evaluated in place.

Every reference has `arm(x_measured)` (binds what the configuration left unspecified to the measured
task coordinates at the arming instant), `evaluate(t)` (fills `x`, `x_dot`, `x_ddot`, the rows of
`stacked` (3, dim)) and `dim`.
QuinticJointReference is coordinate-agnostic: the same quintic serves joint space and the Cartesian
point-to-point (QuinticReference). StackedReference stacks one reference per task of a TaskStack.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from sit_controller.core.jit import kernel


def quintic_blend(t_s: float, duration_s: float) -> tuple[float, float, float]:
    """p(s) = 10 s^3 - 15 s^4 + 6 s^5, s = clip(t / D): returns (p, dp/dt, d2p/dt2)."""
    s = min(max(t_s / duration_s, 0.0), 1.0)
    p = s**3 * (10.0 + s * (-15.0 + 6.0 * s))
    dp = 30.0 * s**2 * (1.0 - s) ** 2 / duration_s
    ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration_s**2
    return p, dp, ddp


_quintic_blend_compiled = kernel(quintic_blend)


class _Reference:
    """Common buffer: `stacked` (3, dim) with rows x, x_dot, x_ddot; `use_buffer` moves them into a
    view of a larger buffer (StackedReference), so that a part writes its rows in place."""

    def _allocate(self, dim: int) -> None:
        self.use_buffer(np.zeros((3, dim)))

    def use_buffer(self, stacked: np.ndarray) -> None:
        stacked[:] = getattr(self, 'stacked', 0.0)
        self.stacked = stacked
        self.x, self.x_dot, self.x_ddot = stacked


class QuinticJointReference(_Reference):
    """x_r(t) = x0 + (x1 - x0) p(t / D): rest-to-rest quintic, holding x1 after D.

    `start` or `goal` may be None: the start is then the measured x at arming, the goal the start.
    `stacked` is the (3, dim) buffer whose rows are x, x_dot, x_ddot.
    """

    def __init__(self, start, goal, duration_s: float, dim: int):
        self._start_given = None if start is None else np.array(start, dtype=float)
        self._goal_given = None if goal is None else np.array(goal, dtype=float)
        self.duration_s = float(duration_s)
        self._allocate(dim)
        self.basis = np.zeros((2, dim))      # rows x0, x1 - x0 (what quintic_fill reads)
        self.start, self.delta = self.basis
        self._holding = False                # evaluated at t >= D: x = goal, rates 0, until re-armed

    def arm(self, x_measured: np.ndarray) -> None:
        """Bind the trajectory at the arming instant (fills an unspecified start from x_measured)."""
        self.start[:] = x_measured if self._start_given is None else self._start_given
        goal = self.start if self._goal_given is None else self._goal_given
        np.subtract(goal, self.start, out=self.delta)
        self._holding = False

    def evaluate(self, t_s: float) -> None:
        """Fill x, x_dot, x_ddot at t_s seconds after arming (compiled `quintic_fill`); constant (no
        work) once t_s >= D has been evaluated."""
        if self._holding and t_s >= self.duration_s:
            return
        quintic_fill(t_s, self.duration_s, self.basis, self.stacked)
        self._holding = t_s >= self.duration_s

    def extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """Componentwise min and max of x_r over the whole trajectory (a monotone blend: the ends)."""
        goal = self.start + self.delta
        return np.minimum(self.start, goal), np.maximum(self.start, goal)

    def peak_speed(self) -> np.ndarray:
        """max_t |x_r_dot|: the quintic peaks at s = 1/2 with 15/8 |delta| / D."""
        return 1.875 * np.abs(self.delta) / self.duration_s


QuinticReference = QuinticJointReference   # the same rest-to-rest quintic, in any coordinates


class SineReference(_Reference):
    """x_r(t) = x0 + A sin(2 pi t / P): x_dot = A w cos(w t), x_ddot = -A w^2 sin(w t), w = 2 pi / P.

    `start` (x0) None: the measured x at arming. `amplitude` is one value or one per component.
    """

    def __init__(self, start, amplitude, period_s: float, dim: int):
        self._start_given = None if start is None else np.array(start, dtype=float)
        self.amplitude = np.broadcast_to(np.array(amplitude, dtype=float), (dim,)).copy()
        self.period_s = float(period_s)
        self.rate_rad_s = 2.0 * math.pi / self.period_s
        self.dim = dim
        self.start = np.zeros(dim)
        self._allocate(dim)

    def arm(self, x_measured: np.ndarray) -> None:
        """x0 = the measured x if no start was configured, else the configured start."""
        self.start[:] = x_measured if self._start_given is None else self._start_given

    def evaluate(self, t_s: float) -> None:
        """Write x_r, x_r_dot, x_r_ddot at t_s into `stacked`."""
        sine_fill(t_s, self.rate_rad_s, self.start, self.amplitude, self.stacked)

    def extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """The (lowest, highest) x_r over all t: x0 -/+ |A|."""
        spread = np.abs(self.amplitude)
        return self.start - spread, self.start + spread

    def peak_speed(self) -> np.ndarray:
        """max_t |x_r_dot| = |A| w."""
        return np.abs(self.amplitude) * self.rate_rad_s


PLANE_AXES = {'xy': (0, 1, 2), 'yz': (1, 2, 0), 'xz': (0, 2, 1)}   # (a, b, normal) world axes


class HypotrochoidReference(_Reference):
    """A hypotrochoid in a coordinate plane (a, b) of the world, theta = 2 pi t / P, k = (R - r) / r:
        a = c_a + (R - r) cos(theta) + d cos(k theta)
        b = c_b + (R - r) sin(theta) - d sin(k theta),      normal coordinate = c_n
    It starts at c + (R - r + d) e_a. `centre` None: the centre is placed so that the curve starts
    at the measured position at arming. Lengths in m, period in s.
    """

    dim = 3

    def __init__(self, big_radius_m: float, small_radius_m: float, pen_distance_m: float, period_s: float,
                 plane: str = 'xy', centre=None):
        self.big_radius_m, self.small_radius_m = float(big_radius_m), float(small_radius_m)
        self.pen_distance_m, self.period_s = float(pen_distance_m), float(period_s)
        self.axes = PLANE_AXES[plane]
        self._centre_given = None if centre is None else np.array(centre, dtype=float)
        self.centre = np.zeros(3)
        self._allocate(3)

    @property
    def start_offset_m(self) -> float:
        """Distance of the start point from the centre along e_a: R - r + d."""
        return self.big_radius_m - self.small_radius_m + self.pen_distance_m

    def arm(self, x_measured: np.ndarray) -> None:
        """The centre: configured, or placed so that the curve starts at the measured x (centre = x - (R - r + d)
        e_a)."""
        if self._centre_given is None:
            self.centre[:] = x_measured
            self.centre[self.axes[0]] -= self.start_offset_m
        else:
            self.centre[:] = self._centre_given

    def evaluate(self, t_s: float) -> None:
        """Write x_r, x_r_dot, x_r_ddot at t_s (theta = w t) into `stacked`."""
        rr, d = self.big_radius_m - self.small_radius_m, self.pen_distance_m
        k = rr / self.small_radius_m
        w = 2.0 * math.pi / self.period_s
        th = w * t_s
        c1, s1, ck, sk = math.cos(th), math.sin(th), math.cos(k * th), math.sin(k * th)
        a, b, _ = self.axes
        self.x[:] = self.centre
        self.x[a] += rr * c1 + d * ck
        self.x[b] += rr * s1 - d * sk
        self.x_dot[a] = w * (-rr * s1 - d * k * sk)
        self.x_dot[b] = w * (rr * c1 - d * k * ck)
        self.x_ddot[a] = w * w * (-rr * c1 - d * k * k * ck)
        self.x_ddot[b] = w * w * (-rr * s1 + d * k * k * sk)


class StackedReference(_Reference):
    """x_r = [x_r1; ...; x_rk]: one reference per task, in the order and sizes of the task stack."""

    def __init__(self, parts, sizes):
        self.parts = tuple(parts)
        self.sizes = tuple(sizes)
        self.dim = sum(self.sizes)
        bounds = np.cumsum((0,) + self.sizes)
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        self._allocate(self.dim)
        for part, s in zip(self.parts, self._slices, strict=True):
            part.use_buffer(self.stacked[:, s])      # each part writes its block of the stack

    def arm(self, x_measured: np.ndarray) -> None:
        """Arm each part on its block of the measured x."""
        for part, s in zip(self.parts, self._slices, strict=True):
            part.arm(x_measured[s])

    def evaluate(self, t_s: float) -> None:
        """Evaluate each part at t_s into its block of `stacked`."""
        for part in self.parts:
            part.evaluate(t_s)


@kernel
def quintic_fill(t_s, duration_s, basis, stacked):
    """[x; x_dot; x_ddot] = [x0 + p delta; p' delta; p'' delta], basis = [x0; delta], in place."""
    p, dp, ddp = _quintic_blend_compiled(t_s, duration_s)
    for i in range(basis.shape[1]):
        delta = basis[1, i]
        stacked[0, i] = basis[0, i] + p * delta
        stacked[1, i] = dp * delta
        stacked[2, i] = ddp * delta


@kernel
def sine_fill(t_s, rate_rad_s, start, amplitude, stacked):
    """[x; x_dot; x_ddot] = [x0 + A sin(w t); A w cos(w t); -A w^2 sin(w t)], in place."""
    s, c = math.sin(rate_rad_s * t_s), math.cos(rate_rad_s * t_s)
    for i in range(start.size):
        a = amplitude[i]
        stacked[0, i] = start[i] + a * s
        stacked[1, i] = a * rate_rad_s * c
        stacked[2, i] = -a * rate_rad_s * rate_rad_s * s
