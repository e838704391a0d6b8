"""Delayed learning (:class:`habsom.pipeline.delayed.DelayedLearning`): a model of the
protocol whose score of a scan never depends on that scan, or the ``delay`` after it, being
learned; delay 0 is the wrapped model bit for bit."""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom import InputError, ParameterError, StateFileError
from habsom.core.protocol import NoveltyModel
from habsom.models.registry import make_model
from habsom.pipeline.delayed import ALARM_QUANTILE, ALARM_WINDOW, DelayedLearning
from habsom.pipeline.delayed import FORMS as FORMS_
from habsom.state import load_state
from tests.unchanged import assert_unchanged, snapshot

DIM = 4
SMALL: dict[str, dict[str, Any]] = {
    "som": {"rows": 3, "cols": 3},
    "gwr": {"max_nodes": 12},
}


def plain(name: str, seed: int = 1, novelty: str = "mismatch") -> NoveltyModel:
    return make_model(name, DIM, seed=seed, novelty=novelty, **SMALL[name])


def wrapped(name: str, delay: int, form: str, seed: int = 1) -> DelayedLearning:
    return DelayedLearning(plain(name, seed), delay, form=form)


def scans(n: int, seed: int) -> np.ndarray:
    """Clustered scans with a jump in the middle (a new object)."""
    rng = np.random.default_rng(seed)
    centres = rng.random((3, DIM))
    X = centres[(np.arange(n) * 3) // max(n, 1)] + 0.05 * rng.standard_normal((n, DIM))
    return np.asarray(X, dtype=np.float64)


def same_state(a: DelayedLearning | NoveltyModel, b: DelayedLearning | NoveltyModel) -> None:
    assert_unchanged(b, snapshot(a))  # type: ignore[arg-type]


MODELS = st.sampled_from(sorted(SMALL))
DELAYS = st.integers(0, 7)
FORMS = st.sampled_from(FORMS_)
EXAMPLES = settings(max_examples=10, deadline=None)


@pytest.fixture(autouse=True)
def _quiet() -> Any:
    with warnings.catch_warnings():  # a small GWR at capacity says so, and keeps working
        warnings.simplefilter("ignore")
        yield


@EXAMPLES
@given(name=MODELS, form=FORMS, n=st.integers(0, 40), seed=st.integers(0, 99))
def test_delay_zero_is_the_model_bit_for_bit(name: str, form: str, n: int, seed: int) -> None:
    X = scans(n, seed)
    ref, d = plain(name), wrapped(name, 0, form)
    assert d.process(X, return_winners=True)[0].tolist() == ref.process(X).tolist()
    ref2, d2 = plain(name), wrapped(name, 0, form)
    for x in X:
        assert d2.step(x) == ref2.step(x)
        assert d2.last_winner == ref2.last_winner
    same_state(ref, d.model)
    same_state(ref2, d2.model)
    assert d.n_pending == 0 and d.n_learned == ref.n_learned


@EXAMPLES
@given(name=MODELS, delay=DELAYS, form=FORMS, seed=st.integers(0, 99), n=st.integers(1, 25))
def test_a_score_waits_for_nothing_after_it(
    name: str, delay: int, form: str, seed: int, n: int
) -> None:
    """``x_t`` is scored by the plain model that has learned exactly the scans before
    ``x_k``, with ``k = t - delay`` (rolling), the start of ``x_t``'s block (block), or some
    ``k`` in ``[t - delay, t]`` (hold): ``x_k .. x_t`` have not been learned. (The deferral
    learns out of order: :func:`test_defer_is_its_reference`.)"""
    X = scans(n, seed)
    d = wrapped(name, delay, form)
    if form == "defer":
        return
    for t in range(n):
        k = d.n_learned
        got = d.step(X[t])
        want = {"rolling": max(0, t - delay), "block": (t // (delay + 1)) * (delay + 1)}
        assert k == want.get(form, k) and t - delay <= k <= t, (t, k)
        ref = plain(name)
        ref.process(X[:k])
        assert got == ref.score(X[t : t + 1])[0], t


def deferred(name: str, X: np.ndarray, delay: int) -> tuple[list[float], list[list[int]]]:
    """The deferral written plainly: each score, and which scans had been learned by then."""
    m = plain(name)
    queue: list[int] = []
    done: list[int] = []
    recent: list[float] = []
    scores: list[float] = []
    learned: list[list[int]] = []
    for t, x in enumerate(X):
        learned.append(list(done))
        s = m.step(x, learn=False)
        scores.append(s)
        level = np.quantile(recent[-ALARM_WINDOW:], ALARM_QUANTILE) if recent else np.inf
        recent.append(s)
        while queue and queue[0] <= t - delay:
            m.step(X[queue[0]])
            done.append(queue.pop(0))
        if s > level:
            queue.append(t)
        else:
            m.step(x)
            done.append(t)
    return scores, learned


@EXAMPLES
@given(name=MODELS, delay=st.integers(1, 7), seed=st.integers(0, 99), n=st.integers(1, 40))
def test_defer_is_its_reference(name: str, delay: int, seed: int, n: int) -> None:
    X = scans(n, seed)
    X[n // 2 :: 3] += 2.0  # something new, now and then
    want, learned = deferred(name, X, delay)
    assert wrapped(name, delay, "defer").process(X).tolist() == want
    d = wrapped(name, delay, "defer")
    for t, done in enumerate(learned):
        # Learned by x_t: nothing from x_t on, everything before x_{t-delay}.
        assert all(i < t for i in done) and set(range(t - delay)) <= set(done)
        assert d.n_learned == len(done)
        d.step(X[t])


def test_hold_holds_only_what_is_novel() -> None:
    """Plain scans are learned at once; a jump to something new is held ``delay`` scans."""
    X = scans(300, 3)[:100]  # the first cluster only
    d = wrapped("som", 6, "hold")
    d.process(X)
    assert d.n_pending <= 1
    new = np.full(DIM, 5.0)
    pending = []
    for _ in range(10):
        d.step(new)
        pending.append(d.n_pending)
    i = pending.index(0)  # held until the first held scan had waited 6 presentations
    assert pending[:i] == list(range(7 - i, 7)) and i >= 5


@EXAMPLES
@given(
    name=MODELS,
    delay=DELAYS,
    form=FORMS,
    seed=st.integers(0, 99),
    cuts=st.lists(st.integers(0, 50), max_size=3),
    learn=st.booleans(),
    forget=st.booleans(),
)
def test_process_is_a_step_loop(
    name: str, delay: int, form: str, seed: int, cuts: list[int], learn: bool, forget: bool
) -> None:
    X = scans(50, seed)
    a, b, c = (wrapped(name, delay, form) for _ in range(3))
    a.process(X[:20])
    b.process(X[:20])
    c.process(X[:20])
    nov, win = a.process(X[20:], learn=learn, forget=forget, return_winners=True)
    one, w1 = [], []
    for x in X[20:]:
        one.append(b.step(x, learn=learn, forget=forget))
        w1.append(b.last_winner)
    assert nov.tolist() == one and win.tolist() == w1
    parts = np.split(X[20:], sorted(set(cuts)))
    pieced = np.concatenate([c.process(p, learn=learn, forget=forget) for p in parts])
    assert pieced.tolist() == nov.tolist()
    assert a.last_winner == b.last_winner == c.last_winner
    for other in (b, c):
        same_state(a, other)
    t = wrapped(name, delay, form).trace(X)
    assert t.novelty.tolist() == wrapped(name, delay, form).process(X).tolist()
    assert np.isfinite(t.distance).all() and np.isfinite(t.efficacy).all()


@pytest.mark.parametrize("block", [False, True])
def test_rolling_and_block_queues(block: bool) -> None:
    X = scans(11, 0)
    d = wrapped("som", 3, "block" if block else "rolling")
    pending = []
    for x in X:
        d.step(x)
        pending.append(d.n_pending)
    assert pending == (([1, 2, 3, 0] * 3)[:11] if block else [1, 2, 3] + [3] * 8)
    assert d.n_learned == 11 - pending[-1]
    d.flush()
    assert d.n_pending == 0 and d.n_learned == 11


def test_score_and_unlearned_calls_change_nothing() -> None:
    d = wrapped("som", 4, "hold")
    d.process(scans(30, 1))
    X = scans(20, 2)
    snap = snapshot(d)  # type: ignore[arg-type]
    first = d.score(X)
    assert d.process(X, learn=False).tolist() == first.tolist()
    for x in X:
        d.step(x, learn=False)
    assert_unchanged(d, snap)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", sorted(SMALL))
@pytest.mark.parametrize("form", FORMS_)
def test_bad_input_refused_state_unchanged(name: str, form: str) -> None:
    d = wrapped(name, 3, form)
    d.process(scans(30, 1))
    d.step(scans(1, 5)[0])
    snap = snapshot(d)  # type: ignore[arg-type]
    bad = scans(10, 3)
    bad[6, 2] = np.nan
    for learn in (True, False):
        with pytest.raises(InputError, match=r"NaN or infinite .*index \(6, 2\)"):
            d.process(bad, learn=learn)
        with pytest.raises(InputError, match="NaN or infinite"):
            d.step(bad[6], learn=learn)
        with pytest.raises(InputError, match="shape"):
            d.step(np.zeros(DIM + 1), learn=learn)
        with pytest.raises(InputError, match="numeric"):
            d.step(["a"] * DIM, learn=learn)
    assert_unchanged(d, snap)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("delay", "form"), [(-1, "rolling"), (1.5, "rolling"), (True, "block"), (2, "later"), (2, 1)]
)
def test_bad_parameters_refused(delay: Any, form: Any) -> None:
    with pytest.raises(ParameterError, match=r"delay|form"):
        DelayedLearning(plain("som"), delay, form=form)


@pytest.mark.parametrize("name", sorted(SMALL))
@pytest.mark.parametrize("form", FORMS_)
def test_save_load_continues_with_the_queue(tmp_path: Path, name: str, form: str) -> None:
    X = scans(120, 4)
    whole = wrapped(name, 5, form)
    full = whole.process(X)
    for cut in (0, 3, 57, 120):
        first = wrapped(name, 5, form)
        head = first.process(X[:cut])
        path = tmp_path / f"d{cut}.npz"
        first.save(path)
        resumed = DelayedLearning.load(path)
        assert resumed.n_pending == first.n_pending and resumed.delay == 5
        assert resumed.form == form and resumed.model.name == name
        same_state(first, resumed)
        tail = resumed.process(X[cut:])
        assert np.concatenate([head, tail]).tolist() == full.tolist()
        same_state(whole, resumed)


def _rewrite(path: Path, change: dict[str, Any]) -> None:
    d = DelayedLearning.load(path)
    meta, arrays = d.state_meta(), d.state_arrays()
    meta.update(change.get("meta", {}))
    arrays.update(change.get("arrays", {}))

    class Forged:
        name = "delayed"

        def state_meta(self) -> dict[str, Any]:
            return meta

        def state_arrays(self) -> dict[str, Any]:
            return arrays

    from habsom.state import save_state

    save_state(path, Forged())  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"arrays": {"pending": np.zeros((4, DIM))}}, "pending_forget has"),
        (
            {
                "arrays": {
                    "pending": np.zeros((4, DIM)),
                    "pending_forget": np.ones(4, bool),
                    "pending_at": np.arange(6, 10),
                }
            },
            "more than the delay",
        ),
        ({"arrays": {"pending": np.zeros((2, DIM + 1))}}, "expected"),
        ({"arrays": {"stray": np.zeros(2)}}, "unexpected arrays"),
        (
            {
                "arrays": {
                    "pending": np.zeros((2, DIM)),
                    "pending_forget": np.ones(2, bool),
                    "pending_at": np.zeros(2, np.int64),
                }
            },
            "pending_at must rise",
        ),
        ({"arrays": {"pending_at": np.arange(5)}}, "pending_at has"),
        ({"arrays": {"pending_at": np.zeros(0)}}, "pending_at has"),
        ({"meta": {"presented": -1}}, "presented"),
        ({"meta": {"delay": -2}}, "delay"),
        ({"meta": {"form": "yes"}}, "form"),
        ({"arrays": {"recent": np.zeros(ALARM_WINDOW + 1)}}, "recent has"),
        ({"meta": {"inner_model": 3}}, "names no wrapped model"),
        ({"meta": {"inner_model": "nosuch"}}, "nosuch"),
    ],
)
def test_inconsistent_state_refused(tmp_path: Path, change: dict[str, Any], match: str) -> None:
    d = wrapped("som", 3, "hold")
    d.process(scans(10, 1))
    path = tmp_path / "d.npz"
    d.save(path)
    _rewrite(path, change)
    with pytest.raises(StateFileError, match=match):
        DelayedLearning.load(path)


def test_plain_and_delayed_files_are_told_apart(tmp_path: Path) -> None:
    m = plain("som")
    m.save(tmp_path / "plain.npz")
    with pytest.raises(StateFileError, match="without delayed learning"):
        DelayedLearning.load(tmp_path / "plain.npz")
    d = wrapped("som", 2, "rolling")
    d.save(tmp_path / "delayed.npz")
    with pytest.raises(StateFileError, match="delayed"):
        load_state(tmp_path / "delayed.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(StateFileError, match=r"not an \.npz"):
        DelayedLearning.load(tmp_path / "junk.npz")
    assert zipfile.is_zipfile(tmp_path / "delayed.npz")


def test_nan_queue_is_not_saved(tmp_path: Path) -> None:
    d = wrapped("som", 2, "rolling")
    d.step(scans(1, 0)[0])
    d._queue[0][0][1] = np.nan  # a queue corrupted in memory
    with pytest.raises(StateFileError, match="pending"):
        d.save(tmp_path / "d.npz")
    assert not (tmp_path / "d.npz").exists()


def test_copy_is_independent() -> None:
    d = wrapped("gwr", 3, "hold")
    d.process(scans(20, 0))
    snap = snapshot(d)  # type: ignore[arg-type]
    c = d.copy()
    X = scans(15, 1)
    want = c.process(X)
    assert_unchanged(d, snap)  # type: ignore[arg-type]
    assert d.process(X).tolist() == want.tolist()
