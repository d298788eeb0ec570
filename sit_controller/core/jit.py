"""The per-tick arithmetic of the core, compiled: `kernel` is numba's nopython JIT with the options
every core kernel uses.

Why: a numpy call costs about 1 us on 7 numbers here whatever it computes, and a tick of the law is
dozens of them; one compiled function per tick costs about 2 us in all (measured: docs/realtime.md).
The kernels work in place on the preallocated arrays of their classes and allocate nothing.

- cache=True: compiled once per machine into __pycache__ (or numba's user cache), loaded after.
- error_model='numpy': x / 0 gives inf or nan like numpy, never a ZeroDivisionError mid-tick.
- no fastmath: IEEE semantics, so that NaN comparisons and the bit-exact replay hold.
"""
from __future__ import annotations

import numba


def kernel(function):
    """numba.njit(function) with the core's options (module docstring)."""
    return numba.njit(cache=True, error_model='numpy')(function)
