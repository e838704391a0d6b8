"""One BLAS thread for the small matrix products of non-learning scoring.

Scoring many scans without learning takes one matrix product per chunk of scans (see
:meth:`habsom.NoveltyFilter.winners`). For a small map such a product is tiny, and OpenBLAS's
own threads then cost more in hand-offs than they give (on a busy 2-core machine about 9x
slower than one thread), so :func:`blas_threads` pins BLAS to one thread around the products
of a small map. Large maps keep BLAS's threading. The limit is process-wide while it holds
(that is how BLAS libraries expose it), and is restored afterwards.
"""

from __future__ import annotations

import functools
from contextlib import AbstractContextManager, nullcontext
from typing import Any, cast

from threadpoolctl import ThreadpoolController

__all__ = ["MIN_ROWS", "SMALL_MAP", "blas_threads"]

#: Maps with at most this many weights (units x inputs) run their products on one thread.
SMALL_MAP = 1 << 16
#: Batches of fewer scans are left alone: switching threads costs tens of microseconds.
MIN_ROWS = 256
#: Threads for the products of a small map; ``None`` leaves BLAS's own setting in force.
THREADS: int | None = 1


@functools.cache
def _controller() -> ThreadpoolController:
    return ThreadpoolController()


def blas_threads(rows: int, map_size: int) -> AbstractContextManager[Any]:
    """A context that limits BLAS to :data:`THREADS` threads for a small map's products."""
    if THREADS is None or rows < MIN_ROWS or map_size > SMALL_MAP:
        return nullcontext()
    return cast(AbstractContextManager[Any], _controller().limit(limits=THREADS, user_api="blas"))
