"""The one place where an adapter's parameters become a model, through the registry.

Both adapters mirror every parameter of the SOM (:class:`~habsom.FilterParams`, plus the
map size) as a parameter of their own, with the defaults read from there, and take
``model=`` (a registry name) and ``model_params=`` (keywords of another model).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from habsom.errors import ParameterError
from habsom.filter import DEFAULT_COLS, DEFAULT_ROWS, FilterParams
from habsom.models.base import NoveltyModel
from habsom.models.readout import ReadoutParams
from habsom.models.registry import MODELS, make_model

__all__ = ["DEFAULTS", "FILTER_PARAMS", "READOUT_PARAMS", "new_model"]

#: Names of the SOM's hyper-parameters, each mirrored as an adapter parameter.
FILTER_PARAMS = tuple(f.name for f in fields(FilterParams))
#: The readout's parameters, which every model takes.
READOUT_PARAMS = tuple(f.name for f in fields(ReadoutParams))
#: Every mirrored parameter's default, from the parameter objects.
DEFAULTS: dict[str, Any] = {
    "rows": DEFAULT_ROWS,
    "cols": DEFAULT_COLS,
    **{name: getattr(FilterParams(), name) for name in FILTER_PARAMS},
}


def new_model(adapter: Any, dim: int, seed: int | None) -> NoveltyModel:
    """A fresh model of input length ``dim`` from the adapter's parameters.

    ``model="som"``: a :class:`~habsom.NoveltyFilter` from ``rows``, ``cols`` and the
    mirrored hyper-parameters. Another model: its ``model_params``, plus the readout
    parameters that differ from their defaults; the SOM's own parameters must then keep
    their defaults (a :class:`~habsom.errors.ParameterError` says which do not).
    """
    name = adapter.model
    if name not in MODELS:
        raise ParameterError(f"model={name!r} must be one of {', '.join(map(repr, MODELS))}")
    extra = adapter.model_params
    if extra is not None and not isinstance(extra, dict):
        raise ParameterError(f"model_params={extra!r} must be a dict of keywords or None")
    extra = dict(extra or {})
    if name == "som":
        if extra:
            raise ParameterError(
                f"model_params={extra!r}: the 'som' model takes its parameters directly"
            )
        params = {k: getattr(adapter, k) for k in DEFAULTS}
        return make_model("som", dim, seed=seed, **params)
    som_only = [
        k for k, v in DEFAULTS.items() if k not in READOUT_PARAMS and getattr(adapter, k) != v
    ]
    if som_only:
        raise ParameterError(
            f"{', '.join(som_only)} set with model={name!r}: these are the 'som' model's"
            f" parameters; pass the {name!r} model's in model_params"
        )
    readout = {k: getattr(adapter, k) for k in READOUT_PARAMS if getattr(adapter, k) != DEFAULTS[k]}
    return make_model(name, dim, seed=seed, **{**readout, **extra})
