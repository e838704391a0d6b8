"""The adapters mirror the default model's parameter table, each with its default."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np
import pytest

from habsom import defaults
from habsom.adapters._params import DEFAULTS, MIRRORED, AdapterParams, new_model
from habsom.models.registry import model_class
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS


def test_the_mirrored_parameters_are_the_default_models_table() -> None:
    table = [p.name for p in model_class(defaults.MODEL).PARAMS]
    assert list(MIRRORED) == table
    own = {f.name for f in fields(AdapterParams)} | {"rows", "cols"}
    assert set(MIRRORED) <= own
    assert set(DEFAULTS) == set(MIRRORED)
    a = AdapterParams()
    for name in MIRRORED:
        if name not in ("rows", "cols"):
            assert getattr(a, name) == DEFAULTS[name], name
    assert (DEFAULTS["rows"], DEFAULTS["cols"]) == (DEFAULT_ROWS, DEFAULT_COLS)


class _Adapter(AdapterParams):
    rows = DEFAULT_ROWS
    cols = DEFAULT_COLS


def test_shared_parameters_reach_another_model() -> None:
    a = _Adapter(model="gwr", alpha=2.0, tau_winner=4.0, model_params={"max_nodes": 9})
    m = new_model(a, 3, 0)
    assert (m.params.alpha, m.params.tau_winner, m.params.max_nodes) == (2.0, 4.0, 9)  # type: ignore[attr-defined]
    assert m.params.tau_neighbour == 10.0  # type: ignore[attr-defined]  # the GWR's own default
    with pytest.raises(ValueError, match="colour not among the 'gwr' model's parameters"):
        new_model(_Adapter(model="gwr", model_params={"colour": 1}), 3, 0)
    som = new_model(_Adapter(eta=0.5), 3, 0)
    som_class: Any = model_class("som")
    want = som_class(3, seed=0, eta=0.5)
    X = np.random.default_rng(0).random((20, 3))
    assert som.process(X).tolist() == want.process(X).tolist()


@pytest.mark.parametrize("module", ["sklearn", "river"])
def test_each_adapter_documents_every_parameter_once(module: str) -> None:
    """The shared entries stand in each docstring in place of their markers, and the
    ``Parameters`` section names every parameter of the adapter exactly once."""
    import importlib
    import re

    mod = importlib.import_module(f"habsom.adapters.{module}")
    cls = next(c for c in (getattr(mod, n) for n in mod.__all__) if isinstance(c, type))
    doc = cls.__doc__ or ""
    assert not re.search(r"^\s*\{\w+\}\s*$", doc, re.MULTILINE), "a marker is left"
    section = doc.split("Parameters\n    ----------\n")[1].split("\n\n")[0]
    entries = re.findall(r"^    (\S[^:\n]*?)(?: :.*)?$", section, re.MULTILINE)
    named = [n.strip() for e in entries for n in e.split(",")]
    params = [f.name for f in fields(cls) if not f.name.startswith("_")]
    assert sorted(named) == sorted(params)
