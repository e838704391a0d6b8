"""The model registry: a name (``"som"``, ``"gwr"``) to a model class, imported lazily.

Each entry is a dotted path ``"module:Class"``, imported only when the model is asked for, so
that naming a model never costs the import of another and a model whose module is absent is
reported as such rather than breaking ``import habsom``. State files store the name; the CLI,
the adapters and the experiments take it.

>>> model_class("som").__name__
'NoveltyFilter'
>>> make_model("som", 16, seed=0, rows=5, cols=5).name
'som'
"""

from __future__ import annotations

import importlib
from typing import Any, cast

from habsom.core.protocol import NoveltyModel
from habsom.errors import ModelNotAvailableError

__all__ = ["MODELS", "available_models", "make_model", "model_class"]

#: Every model habsom knows: name -> ``"module:Class"``.
MODELS: dict[str, str] = {
    "som": "habsom.models.som:NoveltyFilter",
    "gwr": "habsom.models.gwr:GrowingNoveltyFilter",
}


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


def make_model(name: str, dim: int, *, seed: int | None = None, **params: Any) -> NoveltyModel:
    """A fresh model ``name`` for inputs of length ``dim``; ``params`` are its keywords.

    >>> make_model("som", 4, seed=1, novelty="combined").params.novelty
    'combined'
    """
    cls: Any = model_class(name)
    model: NoveltyModel = cls(dim, seed=seed, **params)
    return model
