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
the table printed is quoted in docs/gwr.md. ``--growth`` prints instead the label-free
diagnostics behind the choice of the ``a_T = "auto"`` rule: nodes added per lap or pass.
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
from habsom.experiments.trials import ScanPass, sim_source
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


def new_feature_labels(p: ScanPass, trained: dict[str, str]) -> NDArray[np.bool_]:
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


#: The two label-free calibration rules compared by :func:`growth` (window, quantile).
RULES = {"median of the first 50": (50, 0.5), "90% quantile of the first 200 (default)": (200, 0.9)}


def growth(seed: int = 0) -> str:
    """Label-free diagnostics: GWR nodes added per lap (UCI) and per pass (simulator, A),
    for a_T = 0.95 and for each calibration rule of a_T = "auto" (no test data, no labels)."""
    from habsom.io import read_log
    from habsom.models.gwr import GrowingNoveltyFilter

    warnings.simplefilter("ignore", CapacityWarning)
    X = ranges_to_inputs(read_log(UCI, "uci").values)
    uci_laps = [X[lap] for lap in np.array_split(np.arange(X.shape[0]), 4)[:3]]
    sim = [sim_source("A", trial_seed(seed, "detect-A", i)).inputs for i in range(3)]
    steps = {
        "UCI": np.linalg.norm(np.diff(np.concatenate(uci_laps), axis=0), axis=1),
        "sim A": np.linalg.norm(np.diff(np.concatenate(sim), axis=0), axis=1),
    }
    lines = [
        "| data | a_T | nodes added per lap (UCI) / pass (sim) | nodes after |",
        "|---|---|---|---:|",
    ]
    configs: dict[str, dict[str, Any]] = {"0.95 (the paper)": {}}
    for name, (window, q) in RULES.items():
        configs[f"auto, {name}"] = {
            "activity_threshold": "auto",
            "calibration_window": window,
            "calibration_quantile": q,
        }
    for data, parts in (("UCI", uci_laps), ("sim A", sim)):
        for name, params in configs.items():
            g = GrowingNoveltyFilter(parts[0].shape[1], seed=seed, **params)
            added = []
            for part in parts:
                before = g.insertions
                g.process(part, forget=False)
                added.append(g.insertions - before)
            a_t = g.activity_threshold
            lines.append(
                f"| {data} | {name} (= {a_t:.3g}) | {', '.join(map(str, added))} | {g.n_nodes} |"
            )
    for data, d in steps.items():
        lines.append(
            f"\n{data}: distance between consecutive training scans, median {np.median(d):.3f}, "
            f"median of the first 49 {np.median(d[:49]):.3f}"
        )
    return "\n".join(lines)


def figure(path: Path, seed: int, *, windows: int, width: int, sonars: int) -> None:
    """UCI lap 4 with obstacles, seed ``seed``: the paper's readout and the GWR's combined one,
    learning then scoring, the obstacle windows shaded."""
    from habsom.io import read_log
    from habsom.viz.figures import pyplot, save_figure

    warnings.simplefilter("ignore", CapacityWarning)
    ranges = read_log(UCI, "uci").values
    split = int(np.array_split(np.arange(ranges.shape[0]), 4)[3][0])
    rng = np.random.default_rng(trial_seed(seed, "uci-obstacles", 0))
    test, y = inject_obstacles(ranges[split:], rng, windows=windows, width=width, sonars=sonars)
    Xtr, Xte = ranges_to_inputs(ranges[:split]), ranges_to_inputs(test)
    rows = [
        ("som (paper defaults)", "efficacy", "the paper's filter and readout (efficacy)"),
        ("gwr (a_T auto)", "combined", "GWR, a_T auto, combined readout"),
    ]
    plt = pyplot()
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 4.6), sharex=True)
    t = np.arange(len(y)) / 9.0
    for ax, (config, novelty, title) in zip(axes, rows, strict=True):
        m = make(config, Xtr.shape[1], seed, novelty)
        m.process(Xtr, forget=False)
        score = m.score(Xte)
        edges = np.diff(np.concatenate([[0], y.astype(int), [0]]))
        for lo, hi in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            ax.axvspan(lo / 9.0, hi / 9.0, color="C3", alpha=0.2, lw=0)
        ax.plot(t, score, lw=0.7, color="C0")
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("novelty")
        ax.set_title(f"{title}: AUROC {auroc(score, y):.3f}", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time in lap 4 (s, 9 Hz); shaded: the injected obstacles")
    fig.suptitle(
        f"UCI wall-following robot, lap 4 after learning laps 1-3 (seed {seed})", fontsize=10
    )
    fig.tight_layout()
    save_figure(fig, path)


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
    ap.add_argument(
        "--growth", action="store_true", help="only the label-free growth diagnostics (seed 0)"
    )
    ap.add_argument("--figure", type=Path, help="also draw UCI lap 4 of seed 0 into this PNG")
    args = ap.parse_args()
    if args.figure is not None:
        figure(args.figure, 0, windows=args.windows, width=args.width, sonars=args.sonars)
    if args.growth:
        print(growth())
        return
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
