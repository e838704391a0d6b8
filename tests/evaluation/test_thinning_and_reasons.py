"""Thinned peers, the gap reasons built from measured facts, and the run's timing line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from habsom.cli.benchmark import timing_line
from habsom.evaluation.detectors import DETECTORS, Thinned, stride
from habsom.evaluation.explain import gap_reason, median_facts, scenario_facts
from habsom.evaluation.runner import Config, run_task


class Recorder:
    """A detector that scores each scan by its first input and remembers what it saw."""

    def __init__(self) -> None:
        self.seen: list[np.ndarray] = []

    def fit(self, X: np.ndarray) -> None:
        self.seen.append(X.copy())

    def score(self, X: np.ndarray) -> np.ndarray:
        self.seen.append(X.copy())
        return X[:, 0].astype(np.float64)

    def stream(self, X: np.ndarray) -> np.ndarray:
        return self.score(X)


@given(n=st.integers(1, 400), k=st.integers(1, 9))
def test_a_thinned_detector_sees_every_kth_scan_and_holds_the_last_score(n: int, k: int) -> None:
    X = np.arange(n, dtype=np.float64)[:, None] * np.ones((1, 3))
    inner = Recorder()
    det = Thinned(inner, k)
    for out in (det.score(X), det.stream(X)):
        assert out.shape == (n,)
        # Scan i carries the score of scan k * (i // k): the last one seen, never a later one.
        np.testing.assert_array_equal(out, (np.arange(n) // k) * k)
    det.fit(X)
    for seen in inner.seen:
        np.testing.assert_array_equal(seen, X[::k])


def test_stride_caps_the_scans_a_run_gives() -> None:
    assert stride(None, 10**6) == 1
    for cap in (1, 40, 150):
        for n in (1, cap, cap + 1, 5456):
            k = stride(cap, n)
            assert math.ceil(n / k) <= cap
            assert k == 1 or math.ceil(n / (k - 1)) > cap  # the smallest stride that fits
    with pytest.raises(ValueError, match="at least 1"):
        Thinned(Recorder(), 0)


def test_a_capped_peer_runs_thinned_and_says_so() -> None:
    spec = DETECTORS["RobustRandomCutForest"]
    cap = spec.cap(True)
    assert cap is not None
    rows = run_task("object", 0, Config(quick=True, detectors=("RobustRandomCutForest",))).rows
    for r in rows:
        assert r.status == "ok", r.reason
        assert r.stride == stride(cap, r.n_learn + r.n_test) > 1
        assert f"every {r.stride}" in r.stream_mode and "hold the last score" in r.stream_mode
        assert r.auroc is not None and 0.0 <= r.auroc <= 1.0
        assert r.throughput_scans_s is not None and r.throughput_scans_s > 0


def test_facts_measure_what_changed_in_the_novel_scans() -> None:
    rng = np.random.default_rng(1)
    learn = rng.uniform(0.3, 0.7, (300, 24))
    test = rng.uniform(0.35, 0.65, (120, 24))
    labels = np.zeros(120, dtype=bool)
    labels[40:70] = True
    test[40:70, :3] = 0.02  # three of 24 readings shortened far below anything learned
    f = scenario_facts(learn, test, labels, events=[(40, 70)])
    assert f["outside_novel"] == 1.0 and f["outside_plain"] == 0.0
    assert 3 <= f["changed"] <= 6
    assert f["nn_novel"] > 1.5 * f["nn_plain"]
    assert f["event_scans"] == 30.0 and f["dim"] == 24.0 and f["n_learn"] == 300.0
    # Medians over seeds leave out what is undefined everywhere.
    m = median_facts([f, {**f, "changed": math.nan, "nn_novel": 1.0}])
    assert m["changed"] == f["changed"] and m["nn_novel"] == pytest.approx((f["nn_novel"] + 1) / 2)
    assert "x" not in median_facts([{"x": math.nan}])


FACTS = {
    "nn_novel": 0.5,
    "nn_plain": 0.1,
    "outside_novel": 0.7,
    "outside_plain": 0.01,
    "changed": 3.0,
    "event_scans": 25.0,
    "dim": 24.0,
    "n_learn": 4092.0,
    "n_test": 1364.0,
}


def _reason(**kw: object) -> str:
    args: dict[str, object] = {
        "peer": "ECOD",
        "peer_auroc": 0.82,
        "habsom": "gwr-mismatch",
        "habsom_auroc": 0.70,
        "protocol": "learn-then-score",
        "facts": FACTS,
        "ceiling": 0.75,
        "habsom_other_protocol": None,
    }
    args.update(kw)
    return gap_reason(**args)  # type: ignore[arg-type]


def test_a_gap_reason_follows_the_measured_facts() -> None:
    text = _reason()
    assert "ECOD scores each input's tail" in text
    assert "70% of the novel scans" in text and "1% of the plain" in text
    assert "3 of its 24 inputs" in text and "dilutes" in text
    # Many changed readings: no dilution claim.
    assert "dilutes" not in _reason(facts={**FACTS, "changed": 12.0})
    # A distance peer: the distances and the ceiling, and the map's resolution when the
    # ceiling beats habsom's best.
    text = _reason(peer="KNN", peer_auroc=0.84, ceiling=0.87)
    assert "0.500 from the nearest learned scan" in text and "(5.0x)" in text
    assert "reaches 0.870" in text and "map is coarser" in text
    assert "map is coarser" not in _reason(peer="KNN", ceiling=0.70)
    # Streaming: the refit clause for a batch peer, and the cost of learning as it goes.
    text = _reason(peer="KNN", protocol="streaming", refit_block=545, habsom_other_protocol=0.80)
    assert "refitted once every 545 scans" in text and "a median 25 scans long" in text
    assert "reaches 0.800 under learn-then-score" in text and "costs it 0.100" in text
    assert "reaches 0.870" not in text  # the streaming ceiling learned the test phase too
    assert "under learn-then-score" not in _reason(habsom_other_protocol=0.705)


def test_the_timing_line_says_whether_the_target_holds() -> None:
    load = (3.0, 2.0, 1.0)
    assert timing_line(59.9, 80, quick=True, unrestricted=True, load=load).endswith(": met")
    assert timing_line(60.1, 80, quick=True, unrestricted=True, load=load).endswith("NOT met")
    full = timing_line(299.0, 500, quick=False, unrestricted=True, load=load)
    assert "full default run target: under 300 s wall: met" in full
    assert "load average 3.00" in full
    assert "target" not in timing_line(10, 10, quick=True, unrestricted=False, load=load)
