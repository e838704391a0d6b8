"""The incremental pieces give the batch functions' numbers, value for value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from habsom import NoveltyFilter
from habsom.io import ScanLog, present, read_log
from habsom.io.present import Presenter
from habsom.io.rings import RingAssembler
from habsom.io.stream import OdometryJoin, Scan, collect, iter_scans, log_scans
from habsom.pipeline import ScoreConfig, score_log, score_stream

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data/ros-laserscan/scan_tools_demo_big.bag"
UCI = ROOT / "data/uci-wall-following/sensor_readings_24.data"


def naive_present(
    X: NDArray[np.float64], s: NDArray[np.float64], every_m: float
) -> tuple[list[int], NDArray[np.float64]]:
    """The whole-log presenter as first written (the reference)."""
    marks = np.floor(s / every_m + 1e-9).astype(np.int64)
    keep, rows, last = [0], [X[0]], 0
    for i in range(1, len(s)):
        if marks[i] > marks[last]:
            rows.append(X[last + 1 : i + 1].mean(axis=0))
            keep.append(i)
            last = i
    return keep, np.array(rows)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 80), st.floats(0.01, 0.5), st.integers(0, 2**31), st.integers(1, 5))
def test_presenter_equals_batch(n: int, every: float, seed: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    X = rng.random((n, 3))
    xy = np.cumsum(rng.uniform(-0.1, 0.1, (n, 2)) * rng.integers(0, 2, (n, 1)), axis=0)
    log = ScanLog(X, "inputs", xy=xy)
    keep, rows = naive_present(X, log.path_length(), every)  # type: ignore[arg-type]
    p = present(X, log, every_m=every)
    assert p.index.tolist() == keep
    np.testing.assert_array_equal(p.inputs, rows)
    # streaming from positions alone: the path length summed as it goes, same bits
    pr = Presenter(every_m=every)
    got = [pr.feed(X[i], xy=(float(xy[i, 0]), float(xy[i, 1]))) for i in range(n)]
    shown = [g for g in got if g is not None]
    assert [g.index for g in shown] == keep
    np.testing.assert_array_equal(np.array([g.inputs for g in shown]), rows)
    np.testing.assert_array_equal([g.distance_m for g in shown], p.distance_m)
    pk = Presenter(every_k=k)
    assert [i for i in range(n) if pk.feed(X[i]) is not None] == list(range(0, n, k))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(1, 30), st.integers(0, 2**31))
def test_ring_assembler_on_whole_cycles_equals_cycles(k: int, n: int, seed: int) -> None:
    """Sensors firing in a fixed (shuffled) order, once a cycle: rings are the cycles."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(k)
    values = rng.random((n, k))
    a = RingAssembler()  # channels learnt from the first cycle
    out = []
    for i in range(n):
        for j in order:
            out += a.feed(i * 100 + int(j), f"s{j}", float(values[i, j]))
    last = a.flush()
    if last is not None:
        out.append(last)
    np.testing.assert_array_equal(np.array([r for r, _ in out]), values)
    assert [t for _, t in out] == [i * 100 + int(order[-1]) for i in range(n)]
    assert a.stats.incomplete == 0 and a.stats.complete == n


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40), st.integers(1, 40), st.integers(0, 2**31))
def test_odometry_join_equals_interp(n_odom: int, n_scan: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    to = np.sort(rng.integers(0, 10**6, n_odom))
    ts = np.sort(rng.integers(-(10**5), 11 * 10**5, n_scan))
    xo = rng.normal(size=n_odom)
    want = np.interp(ts.astype(float), to.astype(float), xo)
    j = OdometryJoin(wait=True)
    events = sorted(
        [(int(t), 0, i) for i, t in enumerate(to)] + [(int(t), 1, i) for i, t in enumerate(ts)]
    )
    got: list[Scan] = []
    for _, what, i in events:
        if what == 0:
            got += j.odometry(int(to[i]), float(xo[i]), 0.0)
        else:
            got += j.scan(Scan(np.zeros(1), int(ts[i])))
    got += j.flush()
    assert [s.stamp_ns for s in got] == ts.tolist()
    np.testing.assert_array_equal([s.xy[0] for s in got if s.xy], want)


def test_bag_stream_equals_whole_log_and_score() -> None:
    log = read_log(BAG)
    stream = iter_scans(BAG)
    again = collect(stream)
    np.testing.assert_array_equal(again.values, log.values)
    np.testing.assert_array_equal(again.stamp_ns, log.stamp_ns)
    np.testing.assert_array_equal(again.angles, log.angles)
    config = ScoreConfig(ring=None)
    batch = score_log(BAG, config)
    model = NoveltyFilter(16, seed=0)
    live = list(score_stream(iter_scans(BAG), model, config))
    np.testing.assert_array_equal([s.novelty for s in live], batch.novelty)
    np.testing.assert_array_equal([s.winner for s in live], batch.winners)
    assert isinstance(batch.model, NoveltyFilter)
    np.testing.assert_array_equal(model.weights, batch.model.weights)


def test_uci_stream_with_ring_and_every_k_equals_score_log() -> None:
    config = ScoreConfig(ring=16, every_k=3, forget=False)
    batch = score_log(UCI, config)
    live = list(score_stream(iter_scans(UCI), NoveltyFilter(16, seed=0), config))
    np.testing.assert_array_equal([s.novelty for s in live], batch.novelty)
    np.testing.assert_array_equal(np.array([s.inputs for s in live]), batch.inputs)


def test_log_scans_round_trip() -> None:
    rng = np.random.default_rng(2)
    log = ScanLog(
        rng.random((7, 4)), "inputs", stamp_ns=np.arange(7) * 10, distance_m=np.arange(7.0)
    )
    back = collect(log_scans(log))
    np.testing.assert_array_equal(back.values, log.values)
    np.testing.assert_array_equal(back.distance_m, log.distance_m)


def test_gwr_stream_equals_score_log() -> None:
    from habsom.pipeline import stream_model

    config = ScoreConfig(model="gwr", novelty="combined")
    batch = score_log(BAG, config)
    live = list(score_stream(iter_scans(BAG), stream_model(config, 16), config))
    np.testing.assert_array_equal([s.novelty for s in live], batch.novelty)
    np.testing.assert_array_equal([s.winner for s in live], batch.winners)
