"""Place memories in state files: saved beside the model, resumable, a bad section refused."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from habsom.core.place import PlaceMemory, PlaceStateError
from habsom.core.place_novelty import PlaceFallbackWarning, PlaceNovelty
from habsom.models.registry import make_model
from habsom.state import load_place, load_state, read_place, save_state


def _data(n: int = 160, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    keys = np.tile(np.arange(n // 2) * 0.1, 2)
    X = np.clip(
        0.5 + 0.3 * np.sin(keys[:, None] + np.arange(6)) + rng.normal(0, 0.02, (n, 6)), 0, 1
    )
    return X, keys


def _pair(model: str) -> PlaceNovelty:
    kw: dict[str, Any] = {"rows": 4, "cols": 4} if model == "som" else {"max_nodes": 40}
    return PlaceNovelty(make_model(model, 6, seed=1, novelty="range", **kw))


@pytest.mark.parametrize("model", ["som", "gwr"])
def test_two_halves_with_a_save_between_give_one_run(model: str, tmp_path: Path) -> None:
    X, keys = _data()
    one = _pair(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        whole = one.process(X, keys)
        two = _pair(model)
        first = two.process(X[:70], keys[:70])
        two.save(tmp_path / "s.npz")
        back = PlaceNovelty.load(tmp_path / "s.npz")
        second = back.process(X[70:], keys[70:])
    np.testing.assert_array_equal(whole, np.concatenate([first, second]))
    for k, v in one.memory.state_arrays().items():
        np.testing.assert_array_equal(v, back.memory.state_arrays()[k], err_msg=k)


def test_a_save_while_calibrating_keeps_the_held_scans(tmp_path: Path) -> None:
    _, keys = _data()
    a, b = PlaceMemory(5), PlaceMemory(5)
    w = (np.arange(len(keys)) % 5).astype(np.int64)
    a.process(w[:10], keys[:10])
    assert a.pending == 10
    c = PlaceMemory.from_state(json.loads(json.dumps(a.state_meta())), a.state_arrays())
    np.testing.assert_array_equal(
        c.process(w[10:], keys[10:]).smoothed,
        (b.process(w[:10], keys[:10]), b.process(w[10:], keys[10:]))[1].smoothed,
    )


def test_the_model_alone_still_loads(tmp_path: Path) -> None:
    pn = _pair("gwr")
    X, keys = _data()
    pn.process(X, keys)
    pn.save(tmp_path / "s.npz")
    model = load_state(tmp_path / "s.npz")
    np.testing.assert_array_equal(model.score(X), pn.model.score(X))
    save_state(tmp_path / "plain.npz", pn.model)
    assert load_place(tmp_path / "plain.npz") is None
    with pytest.raises(PlaceStateError, match="no place memory"):
        PlaceNovelty.load(tmp_path / "plain.npz")


def _rewrite(
    src: Path, dst: Path, meta_change: Any = None, arrays: dict[str, Any] | None = None
) -> None:
    """``src`` with its place metadata changed and some place arrays replaced."""
    from habsom.state import _read_file

    name, state, arr = _read_file(src)
    if meta_change is not None:
        meta_change(state["place"])
    for k, v in (arrays or {}).items():
        arr["place__" + k] = v
    meta = {
        "format": "habsom-state",
        "version": 2,
        "model": name,
        **state,
        "arrays": {k: {"dtype": a.dtype.str, "shape": list(a.shape)} for k, a in arr.items()},
    }
    members: dict[str, Any] = {"meta": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)}
    members.update(arr)
    with dst.open("wb") as fh:
        np.savez(fh, **members)


def _set(key: str, value: Any) -> Any:
    def change(meta: dict[str, Any]) -> None:
        meta[key] = value

    return change


def _param(key: str, value: Any) -> Any:
    def change(meta: dict[str, Any]) -> None:
        meta["params"][key] = value

    return change


@pytest.mark.parametrize(
    ("meta_change", "arrays", "match"),
    [
        (_set("n_units", 0), None, "n_units"),
        (_set("n_units", "forty"), None, "n_units"),
        (_set("clock", -1), None, "clock"),
        (_set("tolerance", -0.5), None, "tolerance"),
        (_param("budget", 1 << 60), None, "budget"),
        (_param("budget", 1 << 40), None, "memory"),
        (_param("tau_winner", 0.1), None, "tau_winner"),
        (_param("kind", "pose"), None, "shape"),
        (_set("params", None), None, "params"),
        (None, {"efficacy": np.full((1, 40), 7.0)}, "shape|efficacy"),
        (None, {"keys": np.zeros((0, 1), dtype=np.int64)}, "shape"),
        (None, {"ring": np.array([2.0])}, "ring"),
        (None, {"pending_winners": np.array([99])}, "shape|pending"),
        (None, {"visits": np.zeros(0, dtype=np.int64)}, "shape"),
    ],
)
def test_a_bad_place_section_is_refused(
    tmp_path: Path, meta_change: Any, arrays: Any, match: str
) -> None:
    pn = _pair("gwr")
    X, keys = _data()
    pn.process(X, keys)
    pn.save(tmp_path / "good.npz")
    _rewrite(tmp_path / "good.npz", tmp_path / "bad.npz", meta_change, arrays)
    with pytest.raises(PlaceStateError, match=match):
        load_place(tmp_path / "bad.npz")
    with pytest.raises(PlaceStateError):
        PlaceNovelty.load(tmp_path / "bad.npz")


def test_a_corrupt_efficacy_and_duplicate_places_are_refused(tmp_path: Path) -> None:
    pn = _pair("gwr")
    X, keys = _data()
    pn.process(X, keys)
    pn.save(tmp_path / "good.npz")
    meta, arrays = read_place(tmp_path / "good.npz") or ({}, {})
    bad = dict(arrays, efficacy=arrays["efficacy"] - 2.0)
    with pytest.raises(PlaceStateError, match="efficacy"):
        PlaceMemory.from_state(meta, bad)
    k = arrays["keys"].copy()
    k[1] = k[0]
    with pytest.raises(PlaceStateError, match="twice"):
        PlaceMemory.from_state(meta, dict(arrays, keys=k))
    with pytest.raises(PlaceStateError, match="expected arrays"):
        PlaceMemory.from_state(meta, {k: v for k, v in arrays.items() if k != "ring"})


def test_without_place_keys_the_scan_readout_and_a_warning_once() -> None:
    pn = _pair("gwr")
    X, _ = _data()
    plain = make_model("gwr", 6, seed=1, novelty="range", max_nodes=40)
    with pytest.warns(PlaceFallbackWarning):
        res = pn.trace(X[:50], None)
    assert res.fallback and res.place is None
    np.testing.assert_array_equal(res.novelty, plain.process(X[:50]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pn.trace(X[50:60], None)  # once only


def test_bad_keys_leave_model_and_memory_unchanged() -> None:
    pn = _pair("gwr")
    X, keys = _data()
    pn.process(X[:40], keys[:40])
    before = pn.model.state_arrays(), pn.memory.state_arrays()
    bad = keys[40:80].copy()
    bad[3] = np.nan
    with pytest.raises(Exception, match="NaN"):
        pn.process(X[40:80], bad)
    for old, new in zip(before, (pn.model.state_arrays(), pn.memory.state_arrays()), strict=True):
        for k, v in old.items():
            np.testing.assert_array_equal(v, new[k], err_msg=k)


def test_step_equals_process() -> None:
    X, keys = _data(80)
    a, b = _pair("som"), _pair("som")
    batch = a.process(X, keys)
    steps = [b.step(x, k) for x, k in zip(X, keys, strict=True)]
    np.testing.assert_array_equal(batch, steps)
