"""The one place where an adapter's parameters are declared and become a model.

Both adapters mirror every parameter of the SOM (:class:`~habsom.FilterParams`, plus the
map size) as a parameter of their own, with the defaults read from there, and take
``model=`` (a registry name), ``model_params=`` (keywords of another model) and ``forget=``.
These shared keywords are declared once, as the fields of :class:`AdapterParams`; each
adapter is a dataclass over it, so its ``__init__`` only stores what it is given (as
scikit-learn and River expect) and its signature, which their ``get_params`` and ``clone``
read, lists every parameter with its default.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from habsom import defaults
from habsom.core.protocol import NoveltyModel, NoveltyReadout
from habsom.core.readout import ReadoutParams, Scale
from habsom.errors import ParameterError
from habsom.models.registry import MODELS, make_model
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS, FilterParams, Stimulus

__all__ = ["DEFAULTS", "FILTER_PARAMS", "READOUT_PARAMS", "AdapterParams", "new_model"]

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

_F = FilterParams()


@dataclass(eq=False, repr=False, kw_only=True)
class AdapterParams:
    """The keyword parameters both adapters take (see either adapter for their meaning).

    A base of dataclasses only: ``__init__`` stores the values as given; they are checked
    when a model is made (:func:`new_model`), as scikit-learn asks.
    """

    model: str = defaults.MODEL
    novelty: NoveltyReadout = _F.novelty
    scale: Scale = _F.scale
    scale_quantile: float = _F.scale_quantile
    scale_window: int = _F.scale_window
    scale_refresh: int = _F.scale_refresh
    forget: bool = True
    eta: float = _F.eta
    eta_neighbour: float | None = _F.eta_neighbour
    radius: int = _F.radius
    alpha: float = _F.alpha
    y0: float = _F.y0
    tau_winner: float = _F.tau_winner
    tau_neighbour: float = _F.tau_neighbour
    tau_recover: float = _F.tau_recover
    stimulus: Stimulus = _F.stimulus
    model_params: dict[str, Any] | None = None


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
