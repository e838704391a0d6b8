"""The one place where an adapter's parameters are declared and become a model.

Both adapters mirror every parameter of the default model (:data:`habsom.defaults.MODEL`,
the SOM: its table :data:`~habsom.models.som.params.PARAMS`, map size included) as a
parameter of their own, with the defaults read from there, and take ``model=`` (a registry
name), ``model_params=`` (keywords of another model) and ``forget=``. These shared keywords
are declared once, as the fields of :class:`AdapterParams` (a test holds them to the table);
each adapter is a dataclass over it, so its ``__init__`` only stores what it is given (as
scikit-learn and River expect) and its signature, which their ``get_params`` and ``clone``
read, lists every parameter with its default.
"""

from __future__ import annotations

import re
import textwrap
from dataclasses import dataclass
from typing import Any, TypeVar

from habsom import defaults
from habsom.core.params import by_name
from habsom.core.protocol import NoveltyModel, NoveltyReadout
from habsom.core.readout import Scale
from habsom.errors import ParameterError
from habsom.models.registry import MODELS, make_model, model_class
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS, FilterParams, Stimulus

__all__ = ["DEFAULTS", "MIRRORED", "PARAM_DOCS", "AdapterParams", "documented", "new_model"]

#: The mirrored model's parameters, by name, in its table's order.
MIRRORED = tuple(p.name for p in model_class(defaults.MODEL).PARAMS)
#: Every mirrored parameter's default, from the parameter objects.
DEFAULTS: dict[str, Any] = {
    "rows": DEFAULT_ROWS,
    "cols": DEFAULT_COLS,
    **FilterParams().to_dict(),
}

_F = FilterParams()
_T = TypeVar("_T", bound=type)

#: The entries of the ``Parameters`` section that both adapters' docstrings share, by the
#: name of the marker line (``{name}``) that stands for them there.
PARAM_DOCS = {
    "model": """\
        rows, cols : int, default=10
            Map size.
        model : {"som", "gwr"}, default="som"
            The novelty model, by registry name (:mod:`habsom.models.registry`).
        novelty : {"efficacy", "mismatch", "combined"}, default="efficacy"
            The readout (:mod:`habsom.core.readout`); ``"efficacy"`` is the paper's.
        scale, scale_quantile, scale_window, scale_refresh
            The mismatch's distance scale (``"auto"``: learned from the data) and its settings,
            as in :class:`habsom.NoveltyFilter`.
        """,
    "learning": """\
        forget : bool, default=True
            Let units outside the winner's neighbourhood recover while learning.
        eta, eta_neighbour, radius, alpha, y0, tau_winner, tau_neighbour, tau_recover, stimulus
            As in :class:`habsom.NoveltyFilter` (the paper's values by default).
        model_params : dict, optional
            Keywords of the chosen model that are not parameters above (the SOM's table is
            mirrored; a parameter above that differs from its default goes to any model whose
            table has it, and is refused by one whose table has not).
        """,
}
_MARKER = re.compile(r"^( *)\{(\w+)\}\n", re.MULTILINE)


def documented(cls: _T) -> _T:
    """``cls`` with each marker line of its docstring (``{model}``, ``{learning}``) replaced
    by those entries of :data:`PARAM_DOCS`, at the marker's indent."""
    cls.__doc__ = _MARKER.sub(
        lambda m: textwrap.indent(textwrap.dedent(PARAM_DOCS[m[2]]), m[1]), cls.__doc__ or ""
    )
    return cls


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

    The mirrored parameters that differ from their defaults go to the chosen model, with its
    ``model_params``; each must be in that model's table (a
    :class:`~habsom.errors.ParameterError` names those that are not), and ``model_params``
    may not repeat one of them.
    """
    name = adapter.model
    if name not in MODELS:
        raise ParameterError(f"model={name!r} must be one of {', '.join(map(repr, MODELS))}")
    extra = adapter.model_params
    if extra is not None and not isinstance(extra, dict):
        raise ParameterError(f"model_params={extra!r} must be a dict of keywords or None")
    extra = dict(extra or {})
    clash = [k for k in extra if k in DEFAULTS]
    if clash:
        raise ParameterError(
            f"model_params={extra!r}: {', '.join(clash)} are the adapter's own parameters"
            f" (the {name!r} model takes its parameters directly)"
        )
    table = by_name(model_class(name).PARAMS)
    unknown = [k for k in extra if k not in table]
    if unknown:
        raise ParameterError(
            f"model_params={extra!r}: {', '.join(unknown)} not among the {name!r} model's"
            f" parameters ({', '.join(table)})"
        )
    changed = {k: getattr(adapter, k) for k in MIRRORED if getattr(adapter, k) != DEFAULTS[k]}
    foreign = [k for k in changed if k not in table]
    if foreign:
        raise ParameterError(
            f"{', '.join(foreign)} set with model={name!r}: these are not the {name!r}"
            f" model's parameters; pass the {name!r} model's in model_params"
        )
    return make_model(name, dim, seed=seed, **{**changed, **extra})
