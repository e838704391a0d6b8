"""The checks every novelty model passes (River's ``checks`` pattern): one list, any model.

:func:`yield_checks` gives the checks for one model class and one of its
``test_params()`` configurations; ``tests/models/test_conformance.py`` runs them over the
registry, so a registered model gets the whole suite by existing. The checks:

- its parameter table: every default accepted, every test configuration accepted, a value
  outside a declared bound refused with the parameter named;
- ``process`` equals a ``step`` loop bit for bit (novelty, winners, the whole state), with
  and without learning and forgetting, and ``trace`` agrees with both;
- bad input refused with a clear message and the state unchanged, a bad row anywhere in a
  batch refusing the whole batch;
- ``score`` and every non-learning call change nothing;
- a copy is independent; ``with_params()`` with no change continues as the model would;
- save, load and continue equals never stopping; hostile state files are refused, and a
  pickled payload is never run;
- the same seed gives the same numbers;
- where the model has a picture: its layout, hit counts and browser frame;
- a reference equality check, where the model has a plain reference: a module
  ``tests/models/reference_<name>.py`` (optional; see ``reference_som.py``), or one given to
  :func:`yield_checks` by a model's own tests.
"""

from __future__ import annotations

import importlib
import importlib.util
import io
import json
import os
import pickle
import tempfile
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from habsom import InputError, ParameterError, StateFileError
from habsom.core.params import Interval
from habsom.core.protocol import HasPicture, NoveltyModel
from habsom.state import load_state
from tests.unchanged import assert_unchanged, snapshot

DIM = 4
Factory = Callable[[], NoveltyModel]
Check = Callable[[Any, dict[str, Any]], None]


def make(cls: Any, params: dict[str, Any], seed: Any = 1, dim: int = DIM) -> NoveltyModel:
    """A fresh model of ``cls`` on ``dim`` inputs (warnings such as a full capacity muted)."""
    m: NoveltyModel = cls(dim, seed=seed, **params)
    return m


def stream(n: int, seed: int, dim: int = DIM) -> np.ndarray:
    """Scans from a few clusters (so units habituate), some drifting, a few outliers."""
    rng = np.random.default_rng(seed)
    centres = rng.random((5, dim))
    X = centres[(np.arange(n) * 5) // max(n, 1)] + 0.05 * rng.standard_normal((n, dim))
    X[rng.random(n) < 0.05] = rng.random(dim)
    return np.asarray(X, dtype=np.float64)


def trained(cls: Any, params: dict[str, Any], n: int = 60) -> NoveltyModel:
    m = make(cls, params)
    m.process(stream(n, 0))
    return m


def _states_equal(a: NoveltyModel, b: NoveltyModel) -> None:
    assert_unchanged(b, snapshot(a))


# ---------------------------------------------------------------------------- parameters
def check_parameter_table(cls: Any, params: dict[str, Any]) -> None:
    table = {p.name: p for p in cls.PARAMS}
    assert set(params) <= set(table), f"test_params names {set(params) - set(table)}"
    for name, value in params.items():
        assert table[name].ok(value), f"{name}={value!r} outside its own table"
    m = make(cls, params)
    m.with_params()  # an unchanged copy is accepted
    with pytest.raises(ParameterError, match=r"unknown parameter.*colour"):
        m.with_params(colour="red")
    for p in table.values():
        for c in p.accepted:
            if isinstance(c, Interval) and c.low is not None:
                below = c.low - 1 if c.kind is int else c.low - 0.5
                if not p.ok(below):
                    with pytest.raises(ValueError, match=p.name):
                        make(cls, {**params, p.name: below})
                break


# ---------------------------------------------------------------------------- learning
def check_process_equals_step_loop(cls: Any, params: dict[str, Any]) -> None:
    a = trained(cls, params)
    b = a.copy()
    X = stream(300, 5)
    for learn in (True, False):
        for forget in (True, False):
            nov, win = a.process(X, learn=learn, forget=forget, return_winners=True)
            one, w1 = [], []
            for x in X:
                one.append(b.step(x, learn=learn, forget=forget))
                w1.append(b.last_winner)
            assert nov.dtype == np.float64 and nov.shape == (len(X),)
            assert nov.tolist() == one, (learn, forget)
            assert win.tolist() == w1, (learn, forget)
            assert a.last_winner == b.last_winner
            _states_equal(a, b)


def check_trace_agrees(cls: Any, params: dict[str, Any]) -> None:
    a = trained(cls, params)
    b, c = a.copy(), a.copy()
    X = stream(120, 6)
    for learn in (True, False):
        t = a.trace(X, learn=learn)
        nov, win = b.process(X, learn=learn, return_winners=True)
        assert t.novelty.tolist() == nov.tolist() and t.winners.tolist() == win.tolist()
        assert np.isfinite(t.efficacy).all()
        _states_equal(a, b)
    assert c.score(X).tolist() == c.trace(X, learn=False).novelty.tolist()


def check_score_changes_nothing(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    X = stream(80, 7)
    snap = snapshot(m)
    first = m.score(X)
    m.process(X, learn=False)
    m.trace(X, learn=False, forget=True)
    for x in X[:20]:
        m.step(x, learn=False)
    assert_unchanged(m, snap)
    assert m.score(X).tolist() == first.tolist()
    assert m.process(X, learn=False).tolist() == first.tolist()


def check_copy_is_independent(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    snap = snapshot(m)
    c = m.copy()
    d = m.with_params()
    X = stream(100, 8)
    want = c.process(X)
    assert_unchanged(m, snap)
    assert d.process(X).tolist() == want.tolist()
    assert m.process(X).tolist() == want.tolist()


def check_determinism(cls: Any, params: dict[str, Any]) -> None:
    X = stream(200, 9)
    a, b = make(cls, params, seed=42), make(cls, params, seed=42)
    assert a.process(X).tolist() == b.process(X).tolist()
    _states_equal(a, b)
    g = make(cls, params, seed=np.random.default_rng(42))
    assert g.process(X).tolist() == make(cls, params, seed=42).process(X).tolist()


# ---------------------------------------------------------------------------- bad input
BAD_SCANS: list[tuple[Any, str]] = [
    ([0.1, 0.2, 0.3], r"shape \(4,\)"),
    ([0.1, 0.2, 0.3, 0.4, 0.5], r"shape \(4,\)"),
    ([[0.1, 0.2, 0.3, 0.4]], r"shape \(4,\)"),
    ([0.1, np.nan, 0.3, 0.4], "NaN or infinite values at \\[1\\]"),
    ([0.1, 0.2, np.inf, 0.4], "NaN or infinite"),
    (["a", "b", "c", "d"], "numeric"),
    ([0.1, None, 0.3, 0.4], "NaN or infinite"),
    ({"a": 1}, "numeric|shape"),
    (np.zeros((2, 2, 4)), "shape"),
    (np.full(4, 1e200), r"beyond \+-1e\+150 at \[0, 1, 2, 3\]"),
]
BAD_BATCHES: list[tuple[Any, str]] = [
    (np.zeros((5, 3)), "4 columns"),
    (np.zeros(4), "2-d"),
    (np.zeros((2, 3, 4)), "2-d"),
    ([["x"] * 4], "numeric"),
    ([[0.0] * 4, [0.0] * 3], "numeric"),  # ragged
]


def check_bad_input_refused(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    snap = snapshot(m)
    for x, match in BAD_SCANS:
        for learn in (True, False):
            with pytest.raises(InputError, match=match):
                m.step(x, learn=learn)
    for X, match in BAD_BATCHES:
        for call in (m.process, m.trace, m.score, m.check_batch):
            with pytest.raises(InputError, match=match):
                call(X)
    assert_unchanged(m, snap)


def check_one_bad_row_refuses_the_batch(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    snap = snapshot(m)
    for bad, what in ((np.nan, "NaN or infinite"), (np.inf, "NaN"), (-1e151, "beyond")):
        for row in (0, 57, 99):
            X = stream(100, 2)
            X[row, 2] = bad
            match = f"{what} .*index \\({row}, 2\\)"
            for learn in (True, False):
                with pytest.raises(InputError, match=match):
                    m.process(X, learn=learn)
            with pytest.raises(InputError, match=match):
                m.score(X)
    assert_unchanged(m, snap)


def check_empty_batch(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    snap = snapshot(m)
    assert m.process(np.empty((0, DIM))).shape == (0,)
    assert m.score(np.empty((0, DIM))).shape == (0,)
    assert m.trace(np.empty((0, DIM))).winners.shape == (0,)
    assert_unchanged(m, snap)


# ---------------------------------------------------------------------------- state files
def check_save_load_continues(cls: Any, params: dict[str, Any]) -> None:
    X = stream(400, 3)
    whole = make(cls, params, seed=2)
    full = whole.process(X)
    for cut in (0, 37, 400):
        first = make(cls, params, seed=2)
        head = first.process(X[:cut])
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "m.npz"
            first.save(path)
            resumed = load_state(path)
            assert type(resumed) is cls and resumed.name == cls.name
            assert load_state(path, model=cls.name).n_learned == first.n_learned
        _states_equal(first, resumed)
        tail = resumed.process(X[cut:])
        assert np.concatenate([head, tail]).tolist() == full.tolist()
        _states_equal(whole, resumed)


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _write(path: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w") as zf:
        for n, b in members.items():
            zf.writestr(n, b)


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, a, allow_pickle=True)
    return buf.getvalue()


class _Boom:
    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (os.system, ("touch /tmp/habsom-conformance-pwned",))


def check_hostile_state_files(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    pwned = Path("/tmp/habsom-conformance-pwned")
    pwned.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory() as d:
        good, bad = Path(d) / "m.npz", Path(d) / "bad.npz"
        m.save(good)
        data = good.read_bytes()
        members = _members(good)

        def refused(match: str) -> None:
            with pytest.raises(StateFileError, match=match) as info:
                load_state(bad)
            assert str(bad) in str(info.value)

        for keep in (0.1, 0.5, 0.9, 0.99):
            bad.write_bytes(data[: int(len(data) * keep)])
            refused("npz|corrupt|truncated")
        bad.write_bytes(np.random.default_rng(0).bytes(5000))
        refused("not a habsom-state file")
        flipped = bytearray(data)
        for k in range(100, min(400, len(data)), 7):
            flipped[k] ^= 0xFF
        bad.write_bytes(bytes(flipped))
        refused("")
        bad.write_bytes(pickle.dumps(_Boom()))
        refused("not a habsom-state file")
        arrays = [n for n in members if n != "meta.npy"]
        hostile = np.empty(1, dtype=object)
        hostile[0] = _Boom()
        _write(bad, {**members, arrays[0]: _npy(hostile)})
        refused("corrupt|pickle|dtype")
        _write(bad, {**members, "extra.npy": b"x"})
        refused("expected members")
        _write(bad, {k: v for k, v in members.items() if k != arrays[0]})
        refused("")
        with pytest.raises(StateFileError, match=f"holds a {cls.name!r} model"):
            load_state(good, model=f"not-{cls.name}")
    assert not pwned.exists()


def check_inconsistent_states_refused(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    meta, arrays = m.state_meta(), m.state_arrays()
    for name, a in arrays.items():
        if a.dtype == np.float64 and a.size:
            spoilt = a.copy()
            spoilt.reshape(-1)[0] = np.nan
            with pytest.raises(ValueError):
                cls.from_state(meta, {**arrays, name: spoilt})
        with pytest.raises(ValueError):
            cls.from_state(meta, {k: v for k, v in arrays.items() if k != name})
    with pytest.raises(ValueError):
        cls.from_state({**meta, "n_learned": -1}, arrays)
    with pytest.raises(ValueError):
        cls.from_state({**meta, "params": "x"}, arrays)
    assert json.loads(json.dumps(meta)) == meta  # JSON-able, as the state file needs


# ---------------------------------------------------------------------------- picture
def check_picture(cls: Any, params: dict[str, Any]) -> None:
    m = trained(cls, params)
    if not isinstance(m, HasPicture):
        return  # a model without a picture has nothing more to show (show-map says so)
    X = stream(50, 4)
    winners = m.trace(X, learn=False).winners
    snap = snapshot(m)
    plain, counted = m.map_layout(), m.map_layout(winners)
    assert plain.kind == cls.name and plain.hits is None
    assert counted.hits is not None and int(counted.hits.sum()) == len(X)
    assert counted.hits.shape == counted.efficacy.shape
    assert np.array_equal(plain.efficacy, counted.efficacy)
    header, frame = m.view_header(), m.view_frame()
    assert "kind" in header and frame["kind"] == header["kind"]
    json.dumps(frame, allow_nan=False)
    assert_unchanged(m, snap)


# ---------------------------------------------------------------------------- reference
def reference_module(name: str) -> ModuleType | None:
    """``tests.models.reference_<name>`` when the model has one (a reference is optional)."""
    module = f"tests.models.reference_{name}"
    if importlib.util.find_spec(module) is None:
        return None
    return importlib.import_module(module)


def reference_check(ref: ModuleType) -> Check:
    """The step-by-step comparison with a plain reference.

    ``ref`` provides ``supports(params)``, ``naive(model)`` (the reference started from the
    model's initial state), ``step(naive, x, learn, forget) -> (novelty, winner)``,
    ``assert_same(model, naive)`` and ``ABS`` (the novelty's tolerance; 0: exact).
    """

    def check_matches_reference(cls: Any, params: dict[str, Any]) -> None:
        m = make(cls, params, seed=3)
        naive = ref.naive(m)
        X = stream(400, 11)
        rng = np.random.default_rng(12)
        learn, forget = rng.random(len(X)) < 0.8, rng.random(len(X)) < 0.5
        for i, x in enumerate(X):
            got = m.step(x, learn=bool(learn[i]), forget=bool(forget[i]))
            want, winner = ref.step(naive, x, bool(learn[i]), bool(forget[i]))
            assert got == pytest.approx(want, abs=ref.ABS, rel=0), f"scan {i}"
            assert m.last_winner == winner, f"scan {i}"
        ref.assert_same(m, naive)

    return check_matches_reference


CHECKS: tuple[Check, ...] = (
    check_parameter_table,
    check_process_equals_step_loop,
    check_trace_agrees,
    check_score_changes_nothing,
    check_copy_is_independent,
    check_determinism,
    check_bad_input_refused,
    check_one_bad_row_refuses_the_batch,
    check_empty_batch,
    check_save_load_continues,
    check_hostile_state_files,
    check_inconsistent_states_refused,
    check_picture,
)


def yield_checks(
    cls: Any, params: dict[str, Any], *, reference: ModuleType | None = None
) -> Iterator[Check]:
    """Every check for ``cls`` under ``params``: :data:`CHECKS`, then the reference's
    (``reference``, else ``tests/models/reference_<name>.py``) where it covers ``params``."""
    yield from CHECKS
    ref = reference or reference_module(cls.name)
    if ref is not None and ref.supports(params):
        yield reference_check(ref)


def run(check: Check, cls: Any, params: dict[str, Any]) -> None:
    """Run one check, a model's capacity warnings muted (they say it is full, no more)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        check(cls, params)
