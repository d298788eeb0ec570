"""Many fixed arrays handed to a compiled call as one: a table of their addresses and shapes.

A compiled call converts every array argument from its Python object (a type check, a reference
and a small allocation each, released after the call): about 0.1 us an array back to back, and
several times that on the cold caches of a 1 kHz loop that sleeps between ticks (15 arrays: 3.1 us
p50, 14.5 us p90, against 1.1 / 5.8 us for one; docs/realtime.md). For arrays fixed for the life of
their owners, `buffer_table` writes each one's data address and dims into one int64 array, and a
kernel views them again with `vector_at`, `matrix_at`, `block_at` (numba.carray on the address):
one array converted instead of all of them.

The table reads memory by address, so it is built only from C-contiguous arrays of the dtype and
number of dimensions the kernel views them as (`buffer_table` checks), and whoever passes it keeps
the arrays alive as long as the table (`BufferTable.arrays`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

from sit_controller.core.jit import kernel

ADDRESS, DIMS = 0, 1          # a table row: [data address, dim 0, dim 1, dim 2]
MAX_DIMS = 3


@intrinsic
def _pointer(typingctx, address, dtype):
    """The int64 address as a pointer to the scalars of dtype (a numba number class)."""
    signature = types.CPointer(dtype.dtype)(address, dtype)

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], context.get_value_type(sig.return_type))
    return signature, codegen


@kernel
def _data(table, row, dtype):
    return _pointer(table[row, ADDRESS], dtype)  # type: ignore[call-arg]  # numba supplies typingctx


@kernel
def vector_at(table, row, dtype):
    """The 1-D array of table row `row`, of dtype (np.float64, np.int64, np.uint8)."""
    return numba.carray(_data(table, row, dtype), table[row, DIMS])


@kernel
def matrix_at(table, row, dtype):
    """The 2-D C-contiguous array of table row `row`."""
    return numba.carray(_data(table, row, dtype), (table[row, DIMS], table[row, DIMS + 1]))


@kernel
def block_at(table, row, dtype):
    """The 3-D C-contiguous array of table row `row`."""
    return numba.carray(_data(table, row, dtype),
                        (table[row, DIMS], table[row, DIMS + 1], table[row, DIMS + 2]))


@dataclass(frozen=True)
class BufferTable:
    """`table`: the (len(arrays), 1 + MAX_DIMS) int64 rows; `arrays`: what it points into, kept alive."""

    table: np.ndarray
    arrays: tuple


def buffer_table(rows: tuple[tuple[str, type, int], ...], arrays: tuple) -> BufferTable:
    """The table of arrays, in order: row k views arrays[k] as the C-contiguous array rows[k] = (name,
    dtype, ndim) says (the kernel's one list of its rows). ValueError naming the row if its array is
    not exactly that, or if there are not as many arrays as rows."""
    if len(arrays) != len(rows):
        raise ValueError(f'{len(arrays)} arrays for the {len(rows)} rows {[name for name, _, _ in rows]}')
    table = np.zeros((len(rows), 1 + MAX_DIMS), np.int64)
    for row, ((name, dtype, ndim), array) in enumerate(zip(rows, arrays, strict=True)):
        if not isinstance(array, np.ndarray) or array.dtype != np.dtype(dtype) or array.ndim != ndim \
                or not array.flags.c_contiguous:
            found = (f'{array.dtype} {array.ndim}-D{"" if array.flags.c_contiguous else " strided"}'
                     if isinstance(array, np.ndarray) else type(array).__name__)
            raise ValueError(f'buffer {name!r}: a C-contiguous {np.dtype(dtype)} array of {ndim} dimension(s) '
                             f'is what the kernel reads, got {found}')
        table[row, ADDRESS] = array.ctypes.data
        table[row, DIMS:DIMS + ndim] = array.shape
    return BufferTable(table, tuple(arrays))
