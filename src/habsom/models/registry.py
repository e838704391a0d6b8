"""The model registry: a name (``"som"``, ``"gwr"``) to a model class, imported lazily.

Each entry is a dotted path ``"module:Class"``, imported only when the model is asked for, so
that naming a model never costs the import of another and a model whose module is absent is
reported as such rather than breaking ``import habsom``. State files store the name; the CLI,
the adapters, the experiments and the benchmark take it.

A model outside habsom is a package of its own that declares an entry point in the group
``habsom.models`` (``toy = "mypkg.toy:Toy"`` under ``[project.entry-points."habsom.models"]``
of its ``pyproject.toml``): it is registered when this module is imported, and from then on
``habsom score --model toy``, ``habsom show-map``, the adapters and the benchmark's detector
list take it like the built-in models. :func:`register` does the same from code.

>>> model_class("som").__name__
'NoveltyFilter'
>>> make_model("som", 16, seed=0, rows=5, cols=5).name
'som'
"""

from __future__ import annotations

import importlib
import importlib.metadata
from typing import Any, cast

from habsom.core.protocol import NoveltyModel
from habsom.errors import ModelNotAvailableError, ParameterError

__all__ = [
    "ENTRY_POINTS",
    "MODELS",
    "available_models",
    "discover",
    "make_model",
    "model_class",
    "register",
    "takes",
]

#: The entry-point group a package registers its models in.
ENTRY_POINTS = "habsom.models"

#: Every model habsom knows: name -> ``"module:Class"``.
MODELS: dict[str, str] = {
    "som": "habsom.models.som:NoveltyFilter",
    "gwr": "habsom.models.gwr:GrowingNoveltyFilter",
}


def register(name: str, target: str, *, replace: bool = False) -> None:
    """Register the model class at ``target`` (``"module:Class"``) as ``name``.

    The class is imported when the model is first asked for. Raises
    :class:`~habsom.errors.ParameterError` for a malformed target, or a name taken by
    another target unless ``replace``.
    """
    module, sep, attr = target.partition(":")
    if not (name and name.isidentifier() and sep and module and attr.isidentifier()):
        raise ParameterError(
            f"model {name!r} -> {target!r}: give a name and a target 'module:Class'"
        )
    if MODELS.get(name, target) != target and not replace:
        raise ParameterError(f"model {name!r} is already registered as {MODELS[name]!r}")
    MODELS[name] = target


def discover() -> None:
    """Register every model that an installed package declares in :data:`ENTRY_POINTS`
    (run when this module is imported; again for packages installed since)."""
    for ep in importlib.metadata.entry_points(group=ENTRY_POINTS):
        if ep.name not in MODELS:
            register(ep.name, ep.value)


discover()


def model_class(name: str) -> type[NoveltyModel]:
    """The class registered as ``name``.

    Raises
    ------
    ModelNotAvailableError
        ``name`` is not registered, or its module is not part of this installation.
    """
    try:
        target = MODELS[name]
    except (KeyError, TypeError):
        raise ModelNotAvailableError(
            f"unknown model {name!r}; models: {', '.join(MODELS)}"
        ) from None
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if not module_name.startswith(missing) or not missing:
            raise  # the model's module exists but one of its own imports is missing
        raise ModelNotAvailableError(
            f"model {name!r} is not available in this habsom ({module_name} is not installed)"
        ) from None
    try:
        cls = getattr(module, attr)
    except AttributeError:
        raise ModelNotAvailableError(
            f"model {name!r} is not available: {module_name} has no {attr}"
        ) from None
    return cast(type[NoveltyModel], cls)


def available_models() -> tuple[str, ...]:
    """Names of the registered models that this installation can build."""
    out = []
    for name in MODELS:
        try:
            model_class(name)
        except ModelNotAvailableError:
            continue
        out.append(name)
    return tuple(out)


def takes(name: str, param: str) -> bool:
    """Whether model ``name`` has the parameter ``param`` in its table (a map size: ``rows``).

    >>> takes("som", "rows"), takes("gwr", "rows")
    (True, False)
    """
    return any(p.name == param for p in model_class(name).PARAMS)


def make_model(name: str, dim: int, *, seed: int | None = None, **params: Any) -> NoveltyModel:
    """A fresh model ``name`` for inputs of length ``dim``; ``params`` are its keywords.

    >>> make_model("som", 4, seed=1, novelty="combined").params.novelty
    'combined'
    """
    cls: Any = model_class(name)
    model: NoveltyModel = cls(dim, seed=seed, **params)
    return model
