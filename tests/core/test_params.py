"""The parameter tables: what each declaration accepts, its messages, the CLI's parsing."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from habsom import ParameterError
from habsom.core.params import Interval, Options, Param, check_value, parse
from habsom.models.gwr.params import PARAMS as GWR_PARAMS
from habsom.models.gwr.params import GWRParams
from habsom.models.som.params import PARAMS as SOM_PARAMS
from habsom.models.som.params import FilterParams

RATE = Param("eta", "rate", (Interval(float, 0, 1),))
COUNT = Param("n", "count", (Interval(int, 2, 1 << 24),))
AUTO = Param("a", "threshold", (Interval(float, 0, 1, "right"), Options(("auto",))))
MAYBE = Param("e", "rate or none", (Interval(float, 0, 1), None))


@pytest.mark.parametrize(
    ("param", "value", "message"),
    [
        (RATE, 1.5, "eta=1.5 must lie in [0, 1]"),
        (RATE, "0.5", "eta='0.5' must be a number in [0, 1]"),
        (RATE, True, "eta=True must be a number in [0, 1]"),
        (RATE, float("nan"), "eta=nan must be a number in [0, 1]"),
        (COUNT, 1, "n=1 must lie in [2, 2**24]"),
        (COUNT, 2.5, "n=2.5 must be an integer in [2, 2**24]"),
        (AUTO, 0.0, "a=0.0 must lie in (0, 1] or be 'auto'"),
        (AUTO, "often", "a='often' must be a number in (0, 1] or 'auto'"),
        (MAYBE, 2.0, "e=2.0 must lie in [0, 1] or be None"),
    ],
)
def test_refusals_name_the_parameter_and_what_it_accepts(
    param: Param, value: Any, message: str
) -> None:
    assert not param.ok(value)
    with pytest.raises(ParameterError) as info:
        check_value(param, value)
    assert str(info.value) == message


@given(st.floats(0, 1))
def test_an_interval_accepts_its_closed_range(x: float) -> None:
    assert RATE.ok(x) and AUTO.ok(x) == (x > 0) and MAYBE.ok(x)


def test_accepted_values() -> None:
    assert AUTO.ok("auto") and MAYBE.ok(None) and COUNT.ok(1 << 24) and not COUNT.ok(1 << 25)
    assert not Param("x", "", (Interval(float, 0, None, "neither"),)).ok(0)


@pytest.mark.parametrize(
    ("item", "want"),
    [
        ("eta=0.5", ("eta", 0.5)),
        ("radius=2", ("radius", 2)),
        ("eta_neighbour=none", ("eta_neighbour", None)),
        ("stimulus=distance", ("stimulus", "distance")),
        ("scale=auto", ("scale", "auto")),
        ("scale=0.25", ("scale", 0.25)),
        ("scale-window = 64", ("scale_window", 64)),
    ],
)
def test_parse_types_each_value_by_its_table(item: str, want: tuple[str, Any]) -> None:
    assert parse(SOM_PARAMS, item) == want
    assert type(parse(SOM_PARAMS, item)[1]) is type(want[1])


@pytest.mark.parametrize(
    ("item", "match"),
    [
        ("eta", "must read NAME=VALUE"),
        ("=1", "must read NAME=VALUE"),
        ("colour=red", "unknown parameter 'colour'; this model's parameters: rows, cols, eta"),
        ("eta=2", r"eta=2.0 must lie in \[0, 1\]"),
        ("radius=1.5", r"radius='1.5' must be an integer in \[0, 2\*\*63 - 1\]"),
        ("stimulus=loud", "stimulus='loud' must be one of 'unit', 'distance'"),
    ],
)
def test_parse_refuses(item: str, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        parse(SOM_PARAMS, item)


def test_gwr_values_parse_by_the_gwr_table() -> None:
    assert parse(GWR_PARAMS, "activity_threshold=auto") == ("activity_threshold", "auto")
    assert parse(GWR_PARAMS, "max_nodes=30") == ("max_nodes", 30)
    with pytest.raises(ParameterError, match="unknown parameter 'eta'"):
        parse(GWR_PARAMS, "eta=0.1")


@pytest.mark.parametrize(("cls", "table"), [(FilterParams, SOM_PARAMS), (GWRParams, GWR_PARAMS)])
def test_each_table_is_its_dataclass_and_accepts_its_defaults(cls: Any, table: Any) -> None:
    names = [p.name for p in table if not p.fixed]
    # Every field once, none more (the table keeps the order the docs and the CLI show; the
    # shared readout fields stand first in the dataclass, which inherits them).
    assert len(set(names)) == len(names)
    assert sorted(names) == sorted(cls.__dataclass_fields__)
    defaults = cls().to_dict()
    for p in table:
        if not p.fixed:
            assert p.ok(defaults[p.name]), p.name
