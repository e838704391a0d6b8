"""Detection study: the AUROC of every readout of the habituating SOM and of the GWR.

Every setting is chosen without labels (the models' defaults, or ``"auto"`` settings that
each model sets from the data it learns); the labels are used only to compute the AUROC
(:func:`sklearn.metrics.roc_auc_score`). Two regimes per test stream:

``learn-then-score``
    the model learns the training data (forgetting off), then scores the test stream
    without learning;
``streaming``
    as above, then the test stream is presented with learning on: each scan is scored,
    then learned (forgetting off).

Two data sets:

UCI wall-following robot (24 real sonars, four laps of one room, 9 Hz)
    learn laps 1-3 (the first three quarters of the log; laps are not marked), score lap 4
    with obstacles injected into ``--windows`` windows of ``--width`` scans placed at random
    (seeded) in lap 4: in each, ``--sonars`` adjacent sonars centred on a random bearing
    where the sonars see open space (beyond 2 m throughout the window) read at most a random
    distance in [0.4, 1.0] m, as a box standing there would make them. Positives: the scans
    of the windows.
Simulator (16 sonars, 10 cm a scan)
    learn three 10 m passes of corridor A, score one pass of ``A-object`` (A with a 1 m tall
    box against the left-hand wall, ``habsom/experiments/environments/A-object.toml``) and
    one of ``A*`` (door_2 open). Positives: the scans on which the simulator labels a
    feature that is new or has changed kind relative to A (the object; the open door and
    the box in its doorway).

Run: ``.venv/bin/python scripts/gwr_detection.py`` (10 seeds, about a minute on 2 cores);
the table printed is quoted in docs/gwr.md.
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import roc_auc_score

from habsom import ranges_to_inputs
from habsom.experiments.protocol import trial_seed
from habsom.experiments.trials import Pass, sim_source
from habsom.models.base import NOVELTY_READOUTS, NoveltyModel
from habsom.models.gwr import CapacityWarning
from habsom.models.registry import make_model

ROOT = Path(__file__).resolve().parents[1]
UCI = ROOT / "data" / "uci-wall-following" / "sensor_readings_24.data"

#: The models compared: name -> (registry name, keywords). All label-free.
CONFIGS: dict[str, tuple[str, dict[str, Any]]] = {
    "som (paper defaults)": ("som", {}),
    "gwr (a_T = 0.95)": ("gwr", {}),
    "gwr (a_T auto)": ("gwr", {"activity_threshold": "auto"}),
}
REGIMES = ("learn-then-score", "streaming")
STREAMS = ("UCI lap 4 + obstacles", "sim A-object", "sim A*")

Key = tuple[str, str, str, str]  # config, readout, stream, regime


def make(config: str, dim: int, seed: int, novelty: str) -> NoveltyModel:
    """A fresh model of ``config`` with the readout ``novelty``."""
    name, params = CONFIGS[config]
    return make_model(name, dim, seed=seed, novelty=novelty, **params)


def auroc(scores: NDArray[np.float64], labels: NDArray[np.bool_]) -> float:
    """AUROC of ``scores`` for ``labels``; NaN when a class is absent."""
    if labels.all() or not labels.any():
        return float("nan")
    return float(roc_auc_score(labels, scores))


def inject_obstacles(
    ranges: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    windows: int,
    width: int,
    sonars: int,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``ranges`` with box-like obstacles in ``windows`` non-overlapping windows; the labels."""
    n, ring = ranges.shape
    out = ranges.copy()
    labels = np.zeros(n, dtype=bool)
    slots = rng.choice(n // width, size=windows, replace=False)  # non-overlapping windows
    for slot in slots:
        lo = int(slot) * width
        # The box stands in open space: its bearing is drawn among the sonars that see
        # beyond 2 m throughout the window (the farthest-seeing one if none does).
        far = ranges[lo : lo + width].min(axis=0)
        open_ = np.flatnonzero(far > 2.0)
        centre = int(rng.choice(open_)) if open_.size else int(np.argmax(far))
        near = float(rng.uniform(0.4, 1.0))
        cols = [(centre + k - sonars // 2) % ring for k in range(sonars)]
        out[lo : lo + width, cols] = np.minimum(out[lo : lo + width, cols], near)
        labels[lo : lo + width] = True
    return out, labels


def evaluate(
    models: Callable[[str], NoveltyModel],
    train: Sequence[NDArray[np.float64]],
    tests: dict[str, tuple[NDArray[np.float64], NDArray[np.bool_]]],
    config: str,
) -> dict[Key, float]:
    """AUROC of every readout, test stream and regime for one configuration and seed."""
    out: dict[Key, float] = {}
    for novelty in NOVELTY_READOUTS:
        m = models(novelty)
        for X in train:
            m.process(X, forget=False)
        for stream, (X, y) in tests.items():
            out[config, novelty, stream, "learn-then-score"] = auroc(m.score(X), y)
            out[config, novelty, stream, "streaming"] = auroc(m.copy().process(X, forget=False), y)
    return out


def new_feature_labels(p: Pass, trained: dict[str, str]) -> NDArray[np.bool_]:
    """Scans that see a feature absent from, or of another kind than in, the trained corridor."""
    new = {n for n, k in p.kinds.items() if trained.get(n) != k}
    return np.array([bool(new.intersection(lab)) for lab in p.labels], dtype=bool)


def one_seed(seed: int, *, windows: int, width: int, sonars: int) -> dict[Key, float]:
    from habsom.io import read_log

    warnings.simplefilter("ignore", CapacityWarning)
    ranges = read_log(UCI, "uci").values
    n = ranges.shape[0]
    laps = np.array_split(np.arange(n), 4)
    split = int(laps[3][0])
    rng = np.random.default_rng(trial_seed(seed, "uci-obstacles", 0))
    test_ranges, y = inject_obstacles(
        ranges[split:], rng, windows=windows, width=width, sonars=sonars
    )
    uci_train = [ranges_to_inputs(ranges[:split])]
    uci_test = {STREAMS[0]: (ranges_to_inputs(test_ranges), y)}
    a = [sim_source("A", trial_seed(seed, "detect-A", i)) for i in range(3)]
    trained = dict(a[0].kinds)
    sim_test = {}
    for stream, env in ((STREAMS[1], "A-object"), (STREAMS[2], "A*")):
        p = sim_source(env, trial_seed(seed, "detect-test", STREAMS.index(stream)))
        sim_test[stream] = (p.inputs, new_feature_labels(p, trained))
    out: dict[Key, float] = {}
    for config in CONFIGS:
        out |= evaluate(partial(make, config, 24, seed), uci_train, uci_test, config)
        out |= evaluate(partial(make, config, 16, seed), [p.inputs for p in a], sim_test, config)
    return out


def table(per_seed: list[dict[Key, float]]) -> str:
    """Median AUROC over seeds, one row per model and readout, one column per stream/regime."""
    head = [f"{s}, {r}" for s in STREAMS for r in REGIMES]
    lines = ["| model | readout | " + " | ".join(head) + " |", "|---|---|" + "---:|" * len(head)]
    for config in CONFIGS:
        for novelty in NOVELTY_READOUTS:
            cells = []
            for s in STREAMS:
                for r in REGIMES:
                    v = np.array([q[config, novelty, s, r] for q in per_seed])
                    v = v[~np.isnan(v)]
                    cells.append(f"{np.median(v):.3f}" if v.size else "-")
            lines.append(f"| {config} | {novelty} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--windows", type=int, default=8, help="obstacle windows in UCI lap 4")
    ap.add_argument("--width", type=int, default=15, help="scans per window (9 Hz)")
    ap.add_argument("--sonars", type=int, default=3, help="adjacent sonars a box shortens")
    args = ap.parse_args()
    job = partial(one_seed, windows=args.windows, width=args.width, sonars=args.sonars)
    with ProcessPoolExecutor(args.workers) as pool:
        per_seed = list(pool.map(job, range(args.seeds)))
    print(
        f"Median AUROC over {args.seeds} seeds (obstacles: {args.windows} windows of "
        f"{args.width} scans, {args.sonars} sonars)\n"
    )
    print(table(per_seed))


if __name__ == "__main__":
    main()
