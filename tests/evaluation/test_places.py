"""Place keys: the scenarios' odometry, the runner handing it to place-aware detectors, the
place-restricted ceiling and its rows in the report."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.evaluation import runner as runner_module
from habsom.evaluation.detectors import (
    DEFAULT_DETECTOR,
    DETECTORS,
    PLACE_TOLERANCE_M,
    DetectorSpec,
    NearestNeighbourDetector,
    NearestNeighbourPlaceDetector,
    PlaceDetector,
    Thinned,
)
from habsom.evaluation.errors import EvaluationError
from habsom.evaluation.metrics import auroc
from habsom.evaluation.report import place_table, summarise, verdicts, write_report
from habsom.evaluation.runner import Config, Result, call, run_benchmark, uses_place
from habsom.evaluation.scenarios import DRIFT_SCALE, SCENARIOS, Scenario, build_scenario


@cache
def _scenario(name: str) -> Scenario:
    return build_scenario(name, 0, quick=True)


def test_sim_places_are_odometry_metres_since_each_pass_began() -> None:
    sc = _scenario("door-closes")
    for phase, starts in (("learn", sc.learn_segments), ("test", sc.segments)):
        p = sc.places(phase)
        assert p is not None and p.shape == (len(sc.learn if phase == "learn" else sc.test),)
        assert (p[list(starts)] == 0).all()
        # One scan every 10 cm within each pass (exact odometry).
        for a, b in zip(starts, [*starts[1:], len(p)], strict=True):
            np.testing.assert_allclose(np.diff(p[a:b]), 0.1, atol=1e-9)
    with pytest.raises(EvaluationError, match="phase 'lap' must be 'learn' or 'test'"):
        sc.places("lap")


def test_a_drift_scenario_is_its_base_with_long_test_odometry() -> None:
    assert {f"{b}-drift" for b in ("object", "door", "object-gone", "door-closes")} <= set(
        SCENARIOS
    )
    plain, drift = _scenario("door-closes"), _scenario("door-closes-drift")
    for field in ("learn", "test", "labels", "echo_labels", "twin", "position"):
        np.testing.assert_array_equal(getattr(drift, field), getattr(plain, field))
    dl, dt, pl, pt = (sc.places(ph) for sc in (drift, plain) for ph in ("learn", "test"))
    assert dl is not None and dt is not None and pl is not None and pt is not None
    np.testing.assert_array_equal(dl, pl)
    np.testing.assert_allclose(dt, (1 + DRIFT_SCALE) * pt, rtol=1e-9)
    assert "+5%" in drift.description and "+5%" in drift.place_source


def test_real_logs_have_no_places_and_say_why() -> None:
    uci = build_scenario("uci", 0, quick=True)
    assert uci.places("learn") is None and uci.places("test") is None
    assert "no odometry" in uci.place_source
    laser = build_scenario("laser", 0)
    assert laser.places("test") is None and "no nav_msgs/Odometry" in laser.place_source


def test_place_keys_must_match_the_phases() -> None:
    sc = _scenario("door-closes")
    kw = {f: getattr(sc, f) for f in ("name", "seed", "description", "learn", "test", "labels")}
    kw |= {"position": sc.position, "position_unit": "m", "segments": (0,), "label_source": ""}
    with pytest.raises(EvaluationError, match="place keys"):
        Scenario(**kw, learn_places=np.zeros(3), test_places=sc.test_places)
    with pytest.raises(EvaluationError, match="one phase only"):
        Scenario(**kw, learn_places=sc.learn_places)


# ---------------------------------------------------------------------------- the runner

SEEN: list[tuple[str, int, np.ndarray | None]] = []


class _PlaceToy:
    """Scores each scan by its own place key, and records what it was given."""

    uses_place: ClassVar[bool] = True

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def fit(self, X: np.ndarray, place: np.ndarray | None = None) -> None:
        SEEN.append(("fit", len(X), place))

    def score(self, X: np.ndarray, place: np.ndarray | None = None) -> np.ndarray:
        SEEN.append(("score", len(X), place))
        return np.zeros(len(X)) if place is None else np.asarray(place, dtype=np.float64)

    def stream(self, X: np.ndarray, place: np.ndarray | None = None) -> np.ndarray:
        SEEN.append(("stream", len(X), place))
        return np.zeros(len(X)) if place is None else np.asarray(place, dtype=np.float64)


class _PlainToy:
    """A context-free detector: takes the scans alone (a ``place`` keyword would fail)."""

    def __init__(self, seed: int) -> None:
        pass

    def fit(self, X: np.ndarray) -> None:
        pass

    def score(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(X[:, 0], dtype=np.float64)

    def stream(self, X: np.ndarray) -> np.ndarray:
        return self.score(X)


def test_the_runner_gives_place_aware_detectors_their_places(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    sc = _scenario("door-closes-drift")
    monkeypatch.setattr(runner_module, "build_scenario", lambda *a, **k: sc)
    for name, cls in (("place-toy", _PlaceToy), ("plain-toy", _PlainToy)):
        monkeypatch.setitem(DETECTORS, name, DetectorSpec(name, "test", "numpy", False, cls))
    SEEN.clear()
    cfg = Config(
        seeds=1,
        quick=True,
        detectors=("place-toy", "plain-toy"),
        scenarios=("door-closes-drift",),  # its base not run: every detector runs on it
        memory=False,
    )
    rows = runner_module.run_task("door-closes-drift", 0, cfg).rows
    assert {r.status for r in rows} == {"ok"} and len(rows) == 4
    lp, tp = sc.places("learn"), sc.places("test")
    assert lp is not None and tp is not None
    for r in rows:
        scores = tp if r.detector == "place-toy" else sc.test[:, 0]
        assert r.auroc == pytest.approx(auroc(sc.labels, scores))
    cut = sc.calibration_start
    both = np.concatenate([lp, tp])
    # The probe streams the first scans, then each protocol runs (calibration copy first).
    want = [
        ("stream", 10, lp[:10]),
        ("stream", 50, lp[:50]),
        ("fit", cut, lp[:cut]),
        ("score", len(lp) - cut, lp[cut:]),
        ("fit", len(lp), lp),
        ("score", len(tp), tp),
        ("stream", len(both), both),
    ]
    assert [(w, n) for w, n, _ in SEEN] == [(w, n) for w, n, _ in want]
    for (_, _, seen), (_, _, p) in zip(SEEN, want, strict=True):
        np.testing.assert_array_equal(seen, p)
    assert all(p is not None for _, _, p in SEEN)


def test_a_scenario_without_places_gives_none_and_thinning_keeps_keys_aligned() -> None:
    SEEN.clear()
    X = np.arange(20.0)[:, None]
    assert uses_place(_PlaceToy(0)) and uses_place(Thinned(_PlaceToy(0), 3))
    assert not uses_place(_PlainToy(0)) and isinstance(_PlaceToy(0), PlaceDetector)
    call(_PlaceToy(0), "fit", X, None)
    assert SEEN == [("fit", 20, None)]
    out = call(Thinned(_PlaceToy(0), 3), "score", X, np.arange(20.0) * 2)
    # Every 3rd scan and its own key, the score held for the scans between.
    np.testing.assert_array_equal(out, np.repeat(np.arange(0, 20, 3) * 2.0, 3)[:20])


# ---------------------------------------------------------------------------- the ceiling


def _brute(A: np.ndarray, pa: np.ndarray, B: np.ndarray, pb: np.ndarray, tol: float) -> np.ndarray:
    out = []
    for x, p in zip(A, pa, strict=True):
        d = np.linalg.norm(B - x, axis=1)
        near = np.abs(pb - p) <= tol
        out.append(d[near].min() if near.any() else d.min())
    return np.array(out)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 40), tol=st.sampled_from([0.0, 0.5, 2.0]))
def test_the_place_ceiling_is_the_nearest_scan_near_the_same_place(
    seed: int, n: int, tol: float
) -> None:
    rng = np.random.default_rng(seed)
    L, T = rng.random((n, 4)), rng.random((n + 3, 4))
    pl = rng.integers(0, 6, n).astype(np.float64) * 0.5
    pt = rng.integers(0, 6, n + 3).astype(np.float64) * 0.5
    det = NearestNeighbourPlaceDetector(0, tolerance_m=tol)
    det.fit(L, place=pl)
    np.testing.assert_allclose(det.score(T, place=pt), _brute(T, pt, L, pl, tol))
    # Streaming: each scan against the earlier ones; the first has nothing to be scored by.
    X, p = np.concatenate([L, T]), np.concatenate([pl, pt])
    s = det.stream(X, place=p)
    assert np.isnan(s[0])
    want = [_brute(X[i : i + 1], p[i : i + 1], X[:i], p[:i], tol)[0] for i in range(1, len(X))]
    np.testing.assert_allclose(s[1:], want)


def test_without_places_it_is_the_plain_ceiling_exactly() -> None:
    rng = np.random.default_rng(1)
    L, T = rng.random((300, 16)), rng.random((270, 16))
    plain, here = NearestNeighbourDetector(0), NearestNeighbourPlaceDetector(0)
    plain.fit(L)
    here.fit(L, place=None)
    np.testing.assert_array_equal(here.score(T, place=None), plain.score(T))
    X = np.concatenate([L, T])
    np.testing.assert_array_equal(here.stream(X, place=None), plain.stream(X))
    # Keys all at one place: every learned scan is near, the plain ceiling again.
    here.fit(L, place=np.zeros(len(L)))
    np.testing.assert_array_equal(here.score(T, place=np.zeros(len(T))), plain.score(T))


def test_a_scan_seen_only_elsewhere_is_far_at_this_place() -> None:
    open_, closed = np.zeros((1, 2)), np.ones((1, 2))
    det = NearestNeighbourPlaceDetector(0)
    det.fit(np.concatenate([open_, closed]), place=np.array([2.0, 8.0]))
    # A closed door at 2 m: seen at 8 m only, so as far as the open door it replaced.
    got = det.score(closed, place=np.array([2.0 + PLACE_TOLERANCE_M]))
    assert got[0] == pytest.approx(np.sqrt(2))
    plain = NearestNeighbourDetector(0)
    plain.fit(np.concatenate([open_, closed]))
    assert plain.score(closed)[0] == 0.0


def test_bad_place_keys_and_tolerance_are_refused() -> None:
    det = NearestNeighbourPlaceDetector(0)
    with pytest.raises(EvaluationError, match="place keys"):
        det.fit(np.zeros((3, 2)), place=np.zeros(2))
    with pytest.raises(EvaluationError, match="place keys"):
        det.fit(np.zeros((2, 2)), place=np.array([0.0, np.nan]))
    with pytest.raises(EvaluationError, match="tolerance_m=-1"):
        NearestNeighbourPlaceDetector(0, tolerance_m=-1)


def test_the_report_shows_the_place_ceiling_beside_the_ceiling(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(runner_module, "build_scenario", lambda name, *a, **k: _scenario(name))
    names = ("door-closes", "door-closes-drift")
    assert set(names) <= set(SCENARIOS)
    cfg = Config(
        seeds=1,
        quick=True,
        detectors=("nearest-neighbour", "nearest-neighbour-place"),
        scenarios=names,
        memory=False,
    )
    result: Result = run_benchmark(cfg)
    bench = result.benchmark
    rows = {(r.detector, r.scenario, r.protocol): r for r in bench.rows}
    for pr in cfg.protocols:
        # The plain ceiling does not see the odometry: its drift rows are its base rows.
        plain, drift = (
            rows["nearest-neighbour", names[0], pr],
            rows["nearest-neighbour", names[1], pr],
        )
        assert drift.auroc == plain.auroc and drift.seed == plain.seed
        assert "the run on door-closes: the same scans" in drift.reason and plain.reason == ""
        assert rows["nearest-neighbour-place", names[1], pr].reason == ""  # run, not copied
    assert {(t.detector, t.scenario) for t in result.traces} == {
        (d, sc) for d in cfg.detectors for sc in names
    }
    summaries, _ = summarise(bench.rows)
    table = place_table(summaries, bench)
    assert table.count("| door-closes") == 4 and "place minus plain" in table
    vs = verdicts(summaries, bench)
    assert all(v.place_reference is not None for v in vs) and len(vs) == 4
    write_report(result, tmp_path)
    md = (tmp_path / "BENCHMARK.md").read_text()
    assert "## The ceiling at the same place" in md and "| nearest-neighbour-place |" in md


def test_the_verdict_names_the_place_ceiling_only_where_there_are_places() -> None:
    from dataclasses import replace

    from tests.evaluation.test_events_report import _bench, _summary

    rows = [
        _summary(DEFAULT_DETECTOR, "habsom", 0.5, 1.0, 0.0, 0),
        _summary("KNN", "pyod", 0.5, 1.0, 0.0, 0),
        replace(_summary("nearest-neighbour", "reference", 0.5, 1.0, 0.0, 0), auroc=0.61),
        replace(_summary("nearest-neighbour-place", "reference", 0.5, 1.0, 0.0, 0), auroc=0.83),
    ]
    bench = _bench([r.detector for r in rows])
    plain = verdicts(rows, bench)[0]
    assert plain.reference is not None and plain.reference.detector == "nearest-neighbour"
    assert plain.place_reference is None and "same place" not in plain.sentence()
    bench.scenario_facts = {"object": {"place_keys": 1.0}}
    here = verdicts(rows, bench)[0].sentence()
    assert "ceiling reaches 0.610; restricted to the same place, 0.830." in here
    assert "| object | streaming | 0.610 [0.900, 0.900] | 0.830" in place_table(rows, bench)
