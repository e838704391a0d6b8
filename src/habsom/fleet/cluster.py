"""A local Dask cluster set up the one way the project uses it."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from habsom.errors import MissingExtraError

__all__ = ["local_client"]


@contextmanager
def local_client(n_workers: int) -> Iterator[Any]:
    """A ``distributed.Client`` of a local cluster, closed on exit.

    ``n_workers`` single-threaded worker processes (the scoring kernels use one core each),
    bound to 127.0.0.1, with no dashboards.

    Raises
    ------
    ImportError
        If Dask's ``distributed`` is not installed (the ``dask`` extra).
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise MissingExtraError.of("dask", "Dask is needed") from None
    with (
        LocalCluster(  # type: ignore[no-untyped-call]
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
            worker_dashboard_address=None,
        ) as cluster,
        Client(cluster, timeout="60s") as client,  # type: ignore[no-untyped-call]
    ):
        yield client
