"""One declared source for every default: no copy of a parameter's default has drifted."""

from __future__ import annotations

import inspect
from dataclasses import fields
from typing import Any

import pytest

from habsom import FilterParams, NoveltyFilter
from habsom.core.habituation import HabituationParams
from habsom.core.readout import ReadoutParams
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS
from tests.naive import Spec

SOM = {"rows": DEFAULT_ROWS, "cols": DEFAULT_COLS} | {
    f.name: f.default for f in fields(FilterParams)
}


def defaults(fn: Any) -> dict[str, Any]:
    return {
        k: p.default
        for k, p in inspect.signature(fn).parameters.items()
        if p.default is not inspect.Parameter.empty
    }


def test_filter_params_take_the_shared_defaults() -> None:
    for shared in (HabituationParams, ReadoutParams):
        for f in fields(shared):
            assert SOM[f.name] == f.default, f.name


def test_the_filter_signature() -> None:
    d = defaults(NoveltyFilter)
    d.pop("seed")
    assert d == SOM


@pytest.mark.parametrize("adapter", ["sklearn", "river"])
def test_the_adapters(adapter: str) -> None:
    from habsom.adapters.river import HabSOMAnomaly
    from habsom.adapters.sklearn import HabSOMNovelty

    d = defaults(HabSOMNovelty if adapter == "sklearn" else HabSOMAnomaly)
    assert {k: d[k] for k in SOM} == SOM
    assert d["model"] == "som"


def test_the_naive_reference() -> None:
    d = defaults(Spec)
    assert d and d == {k: SOM[k] for k in d}


def test_the_command_line() -> None:
    from habsom.cli import _options

    assert {k: _options.DEFAULTS[k] for k in SOM} == SOM


def test_the_readout_fields_are_declared_once_and_keyword_only() -> None:
    """Both models' records inherit the readout's fields from one declaration, keyword-only,
    so that each record's own positional order is what it was."""
    from habsom.core.readout import ReadoutFields
    from habsom.models.gwr import GWRParams

    names = [f.name for f in fields(ReadoutFields)]
    assert names == ["novelty", "scale", "scale_quantile", "scale_window", "scale_refresh"]
    for cls in (FilterParams, GWRParams, ReadoutParams):
        assert issubclass(cls, ReadoutFields)
        got = {f.name: f for f in fields(cls)}
        for f in fields(ReadoutFields):
            assert got[f.name].kw_only and got[f.name].default == f.default, (cls, f.name)
    assert FilterParams(0.3).eta == 0.3
    assert GWRParams(0.5).activity_threshold == 0.5
    assert GWRParams(novelty="mismatch").readout.novelty == "mismatch"
