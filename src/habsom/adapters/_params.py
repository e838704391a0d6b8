"""The one place where an adapter's hyper-parameters become a :class:`~habsom.NoveltyFilter`."""

from __future__ import annotations

from dataclasses import fields

from habsom.filter import FilterParams, NoveltyFilter

#: Names of the filter's hyper-parameters, each mirrored as an adapter parameter.
FILTER_PARAMS = tuple(f.name for f in fields(FilterParams))


def new_filter(adapter: object, dim: int, seed: int | None) -> NoveltyFilter:
    """A fresh filter of input length ``dim`` from the adapter's ``rows``, ``cols`` and
    hyper-parameters (attributes named as in :class:`~habsom.FilterParams`)."""
    params = {name: getattr(adapter, name) for name in FILTER_PARAMS}
    return NoveltyFilter(dim, adapter.rows, adapter.cols, seed=seed, **params)  # type: ignore[attr-defined]
