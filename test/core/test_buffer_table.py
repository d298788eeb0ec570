"""core.buffer_table: a kernel's views of a table row are the arrays themselves (what it writes
shows in them, what it reads is theirs), and a table is only built from arrays the kernel can read
that way."""
import numpy as np
import pytest

from sit_controller.core.buffer_table import block_at, buffer_table, matrix_at, vector_at
from sit_controller.core.jit import kernel


@kernel
def _write_through(table):
    """Each view's element sum, then every element of each view incremented by its row number + 1."""
    vector, matrix, block, counts = (vector_at(table, 0, np.float64), matrix_at(table, 1, np.float64),
                                     block_at(table, 2, np.float64), vector_at(table, 3, np.uint8))
    sums = (vector.sum(), matrix.sum(), block.sum(), counts.astype(np.float64).sum())
    vector += 1.0
    matrix += 2.0
    block += 3.0
    counts += np.uint8(4)
    return sums


def test_a_kernel_works_in_place_on_the_arrays_of_its_table_rows():
    rng = np.random.default_rng(7)
    vector, matrix, block = rng.normal(size=5), rng.normal(size=(3, 4)), rng.normal(size=(2, 3, 4))
    counts = np.arange(6, dtype=np.uint8)
    before = [a.copy() for a in (vector, matrix, block, counts)]
    table = buffer_table((('vector', np.float64, 1), ('matrix', np.float64, 2), ('block', np.float64, 3),
                          ('counts', np.uint8, 1)), (vector, matrix, block, counts))
    sums = _write_through(table.table)
    assert list(sums) == pytest.approx([a.astype(float).sum() for a in before], rel=1e-12)
    for increment, (after, original) in enumerate(zip((vector, matrix, block, counts), before, strict=True), 1):
        np.testing.assert_array_equal(after, original + np.array(increment, original.dtype))
    assert all(kept is array for kept, array in zip(table.arrays, (vector, matrix, block, counts), strict=True))


@pytest.mark.parametrize(('array', 'found'), [
    (np.zeros((2, 4))[:, ::2], 'float64 2-D strided'),          # a strided view: carray would read past it
    (np.zeros((2, 4), np.float32), 'float32 2-D'),
    (np.zeros(8), 'float64 1-D'),
    ([[0.0] * 4] * 2, 'list'),
])
def test_a_table_refuses_an_array_the_kernel_would_misread_naming_it(array, found):
    wanted = r"buffer 'W': a C-contiguous float64 array of 2 dimension\(s\) is what the kernel reads, got "
    with pytest.raises(ValueError, match=wanted + found):
        buffer_table((('layout', np.int64, 1), ('W', np.float64, 2)), (np.zeros(3, np.int64), array))


def test_a_table_refuses_arrays_that_do_not_match_its_rows_in_number():
    with pytest.raises(ValueError, match=r"1 arrays for the 2 rows \['layout', 'W'\]"):
        buffer_table((('layout', np.int64, 1), ('W', np.float64, 2)), (np.zeros(3, np.int64),))
