"""Progress of long runs (sit-compare, sit-bench, the soak, sit-sweep): one tqdm bar, the same way
everywhere. On stderr, and silent when stderr is not a terminal (CI logs, pipes): tqdm's
`disable=None`."""
from __future__ import annotations

from collections.abc import Iterable

from tqdm import tqdm


def progress(iterable: Iterable | None = None, *, total: float | None = None, desc: str = '',
             unit: str = 'it', **options) -> tqdm:
    """A tqdm bar over iterable (or updated by hand up to total), disabled off a terminal."""
    return tqdm(iterable, total=total, desc=desc, unit=unit, disable=None, dynamic_ncols=True, **options)
