"""The per-tick arithmetic of the core, compiled: `kernel` is numba's nopython JIT with the options
every core kernel uses.

Why: a numpy call costs about 1 us on 7 numbers here whatever it computes, and a tick of the law is
dozens of them; one compiled function per tick costs about 2 us in all (measured: docs/realtime.md).
The kernels work in place on the preallocated arrays of their classes and allocate nothing.

- cache=True: compiled once and loaded after. numba invalidates a cached kernel when its own file
  changes but not when a kernel it calls changes (law_tick.sit_tick inlines constraints.constraint_tick,
  ...), so the cache lives in a directory named by a hash of every file that defines a kernel or a
  function a kernel compiles (KERNEL_SOURCES): any edit there starts a fresh cache.
  $SIT_NUMBA_CACHE_DIR, else $XDG_CACHE_HOME or ~/.cache, + sit_controller/numba-<hash>.
- error_model='numpy': x / 0 gives inf or nan like numpy, never a ZeroDivisionError mid-tick.
- no fastmath: IEEE semantics, so that NaN comparisons and the bit-exact replay hold.

`compiled_entry` skips numba's type dispatch on each call (it types every argument again: ~0.05 us
each, 0.6 us of the law's 13-argument tick) for a call whose argument types are fixed by construction.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parents[1]
KERNEL_SOURCES = tuple(_PACKAGE / name for name in (
    'core/jit.py', 'core/generators.py', 'core/constraints.py', 'core/saturation.py', 'core/references.py',
    'core/tasks.py', 'core/law_tick.py', 'core/bounds.py', 'models/velocity_limits.py',
    'core/buffer_table.py', 'core/joint_vectors.py', 'core/law_table.py', 'ros/decisions/stamp_rule.py',
    'ros/loop/raw_state.py', 'ros/loop/good_path.py'))


def cache_dir() -> Path:
    """The numba cache directory of this exact set of kernel sources."""
    digest = hashlib.sha256()
    for path in KERNEL_SOURCES:
        digest.update(path.read_bytes())
    root = os.environ.get('SIT_NUMBA_CACHE_DIR') or Path(
        os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache') / 'sit_controller'
    return Path(root) / f'numba-{digest.hexdigest()[:16]}'


numba.config.CACHE_DIR = str(cache_dir())  # type: ignore[attr-defined]  # set from the environment by numba


def kernel(function):
    """numba.njit(function) with the core's options (module docstring)."""
    return numba.njit(cache=True, error_model='numpy')(function)


def compiled_entry(dispatcher, *example_args):
    """The compiled function of kernel `dispatcher` for the numba types of example_args (loaded or
    compiled now), called without the per-call type dispatch. It converts, it does not check: an
    argument of another type (an int64 array where float64 was compiled) is read as garbage, so only
    calls whose every argument is of the example's type by construction (a class's own preallocated
    buffers and Python floats) may use it."""
    return dispatcher.compile(tuple(numba.typeof(value) for value in example_args))
