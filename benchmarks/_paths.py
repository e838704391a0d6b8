"""Which non-learning scoring path a benchmark times (see ``habsom.models.som._kernels_score``)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def scoring_path(
    threads: int | None, direct: bool = True, blas: int | None = 1, screen: bool = True
) -> Iterator[None]:
    """Score on ``threads`` threads (``None``: the default, every core), by the direct
    kernel or the matrix-product path, with BLAS on ``blas`` threads (``None``: its own), and
    long calls screened in single precision or not (``screen``)."""
    from habsom import _blas
    from habsom.models.som import _kernels_score as KS

    old = (os.environ.get(KS.THREADS_ENV), KS.DIRECT_MAX_DIM, _blas.THREADS, KS.SCREEN_MIN_ROWS)
    if threads is None:
        os.environ.pop(KS.THREADS_ENV, None)
    else:
        os.environ[KS.THREADS_ENV] = str(threads)
    KS.DIRECT_MAX_DIM = old[1] if direct else 0
    _blas.THREADS = blas
    KS.SCREEN_MIN_ROWS = old[3] if screen else sys.maxsize
    try:
        yield
    finally:
        if old[0] is None:
            os.environ.pop(KS.THREADS_ENV, None)
        else:
            os.environ[KS.THREADS_ENV] = old[0]
        KS.DIRECT_MAX_DIM, _blas.THREADS, KS.SCREEN_MIN_ROWS = old[1], old[2], old[3]
