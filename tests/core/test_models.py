"""The model protocol, the registry and the match-aware readouts of the SOM."""

from __future__ import annotations

import importlib.util
import math
from typing import Any

import numpy as np
import pytest

from habsom import NoveltyFilter
from habsom.errors import HabsomError, InputError, ModelNotAvailableError, StateFileError
from habsom.models import NoveltyModel, Trace
from habsom.models.registry import available_models, make_model, model_class


def test_the_filter_satisfies_the_protocol() -> None:
    f = NoveltyFilter(4, 3, 3, seed=0)
    assert isinstance(f, NoveltyModel)
    assert NoveltyFilter.name == "som"
    assert isinstance(f.trace(np.zeros((2, 4)), learn=False), Trace)


def test_registry() -> None:
    assert model_class("som") is NoveltyFilter
    assert "som" in available_models()
    m = make_model("som", 5, seed=3, rows=2, cols=3, novelty="mismatch")
    assert isinstance(m, NoveltyFilter)
    assert (m.rows, m.cols, m.dim, m.params.novelty) == (2, 3, 5, "mismatch")
    assert np.array_equal(m.weights, NoveltyFilter(5, 2, 3, seed=3).weights)
    with pytest.raises(ModelNotAvailableError, match="unknown model 'nope'; models: som, gwr"):
        model_class("nope")


def test_gwr_is_reported_until_it_exists() -> None:
    if importlib.util.find_spec("habsom.models.gwr") is None:
        with pytest.raises(ModelNotAvailableError, match="model 'gwr' is not available"):
            model_class("gwr")
        assert "gwr" not in available_models()
    else:
        assert model_class("gwr").name == "gwr"
        assert "gwr" in available_models()


def test_errors_share_one_base() -> None:
    from habsom._atomic import OutputError
    from habsom.errors import ParameterError
    from habsom.sim.errors import EnvironmentFileError, SimulationParameterError
    from habsom.transports.base import TransportError

    for cls in (
        InputError,
        StateFileError,
        ModelNotAvailableError,
        ParameterError,
        OutputError,
        EnvironmentFileError,
        SimulationParameterError,
    ):
        assert issubclass(cls, HabsomError) and issubclass(cls, ValueError)
    assert issubclass(TransportError, HabsomError) and issubclass(TransportError, RuntimeError)
    with pytest.raises(HabsomError):
        NoveltyFilter(2, seed=0).step([0.0])


READOUTS: list[dict[str, Any]] = [
    {"novelty": "mismatch"},
    {"novelty": "combined"},
    {"novelty": "combined", "scale": 0.3},
    {"novelty": "mismatch", "scale_window": 7, "scale_refresh": 3, "scale_quantile": 0.9},
    {"novelty": "combined", "stimulus": "distance", "tau_winner": 30.0},
]


@pytest.mark.parametrize(
    "params", READOUTS, ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items())
)
@pytest.mark.parametrize("learn", [True, False])
@pytest.mark.parametrize("forget", [True, False])
def test_readouts_process_equals_steps(params: dict[str, Any], learn: bool, forget: bool) -> None:
    rng = np.random.default_rng(4)
    a = NoveltyFilter(6, 4, 5, seed=1, **params)
    a.process(rng.random((150, 6)))  # a learned scale and some habituation first
    b = a.copy()
    X = np.vstack([rng.random((1500, 6)), a.weights.reshape(-1, 6)])  # exact matches too
    t = a.trace(X, learn=learn, forget=forget)
    for k, x in enumerate(X):
        assert b.step(x, learn=learn, forget=forget) == t.novelty[k]
        assert b.last_winner == t.winners[k]
        assert b.last_distance == t.distance[k]
    assert a.scale == b.scale
    assert np.array_equal(a.weights, b.weights) and np.array_equal(a.efficacy, b.efficacy)
    if not learn:
        assert np.array_equal(a.score(X), t.novelty)


def naive_readout(f: NoveltyFilter, x: np.ndarray, scale: float | None) -> tuple[float, float]:
    """(mismatch, combined) from the definitions, with plain Python arithmetic."""
    w = f.weights.reshape(-1, f.dim)
    y = f.efficacy.reshape(-1)
    d = [sum((float(wi) - float(xi)) ** 2 for wi, xi in zip(u, x, strict=True)) for u in w]
    c = d.index(min(d))
    delta = math.sqrt(d[c])
    m = 1.0 if scale is None else (0.0 if delta == 0 else 1 - math.exp(-delta / scale))
    p = f.params
    floor = p.y0 - 1 / p.alpha
    e = min(max((y[c] - floor) / (p.y0 - floor), 0.0), 1.0)
    return m, 1 - (1 - m) * (1 - e)


def test_readout_definitions() -> None:
    rng = np.random.default_rng(5)
    X = rng.random((300, 3))
    f = NoveltyFilter(3, 3, 3, seed=2, novelty="mismatch")
    g = NoveltyFilter(3, 3, 3, seed=2, novelty="combined")
    for x in X:
        m, c = naive_readout(f, x, f.scale)
        assert f.step(x) == pytest.approx(m, abs=1e-12)
        assert g.step(x) == pytest.approx(c, abs=1e-12)
    assert f.scale is not None and 0 < f.scale < 1


def test_first_scan_is_unmatched_and_exact_match_is_not() -> None:
    f = NoveltyFilter(2, 2, 2, seed=0, novelty="mismatch")
    assert f.scale is None
    assert f.score([[0.3, 0.3]])[0] == 1.0  # nothing learned: nothing matches
    f.step([0.3, 0.3])
    w = f.weights.reshape(-1, 2)
    assert f.score(w[3:4])[0] == 0.0  # an input on a unit's weights matches perfectly


def test_auto_scale_is_the_quantile_of_recent_learned_distances() -> None:
    rng = np.random.default_rng(6)
    window, refresh, q = 9, 4, 0.7
    f = NoveltyFilter(4, 3, 3, seed=0, scale_window=window, scale_refresh=refresh, scale_quantile=q)
    seen: list[float] = []
    scale = None
    for t, x in enumerate(rng.random((60, 4))):
        if t % 5 == 4:  # non-learning steps record nothing
            f.step(x, learn=False)
            assert f.scale == scale
            continue
        f.step(x)
        assert f.last_distance is not None
        seen.append(f.last_distance)
        n = len(seen)
        if n <= refresh or n % refresh == 0:
            recent = sorted(seen[-window:])
            scale = recent[max(math.ceil(q * len(recent)) - 1, 0)]
        assert f.scale == scale


def test_with_params_keeps_the_learned_scale() -> None:
    f = NoveltyFilter(4, 3, 3, seed=0)
    f.process(np.random.default_rng(0).random((50, 4)))
    g = f.with_params(novelty="combined")
    assert g.scale == f.scale is not None
    assert f.with_params(scale_window=10).scale is None
    assert f.with_params(scale=0.5).scale == 0.5
    with pytest.raises(ValueError, match="unknown parameter"):
        f.with_params(colour="red")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"novelty": "surprise"}, "novelty='surprise' must be one of"),
        ({"scale": 0.0}, "scale"),
        ({"scale": "big"}, "scale"),
        ({"scale": float("inf")}, "scale"),
        ({"scale_quantile": 0.0}, "scale_quantile"),
        ({"scale_window": 0}, "scale_window"),
        ({"scale_refresh": 1.5}, "scale_refresh"),
    ],
)
def test_readout_parameters_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        NoveltyFilter(3, **kwargs)
