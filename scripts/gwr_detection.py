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

The data are the project's labelled scenarios (:mod:`habsom.evaluation.scenarios`, the same
definitions ``habsom benchmark`` uses), each built from the seed:

``uci``
    the UCI wall-following robot (24 real sonars, four laps of one room, 9 Hz): learn laps
    1-3, score lap 4 with 8 obstacles added (a post 50 cm across passing the robot on one
    side, 20-60 scans each); positives: the scans whose inputs an obstacle changed.
``object``
    learn three 10 m passes of corridor A, score two passes of A with a 1 m tall cardboard
    box against the left-hand wall (``habsom/sim/environments/A_object.toml``);
``door``
    the same learning, score two passes of A* (door_2 open onto an office). Positives in
    the simulator: the scans on which some sonar reads more than 5 cm from what it read on
    the same pass without the change (the scenario's observable labels).

Run: ``.venv/bin/python scripts/gwr_detection.py`` (10 seeds, a few minutes on 2 cores);
the table printed is quoted in docs/gwr.md. ``--growth`` prints instead the label-free
diagnostics behind the choice of the ``a_T = "auto"`` rule: nodes added per lap or pass.
"""

from __future__ import annotations

import argparse
import itertools
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import roc_auc_score

from habsom.core.protocol import NOVELTY_READOUTS, NoveltyModel
from habsom.evaluation.scenarios import Scenario, build_scenario
from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter
from habsom.models.registry import make_model

#: The models compared: name -> (registry name, keywords). All label-free.
CONFIGS: dict[str, tuple[str, dict[str, Any]]] = {
    "som (paper defaults)": ("som", {}),
    "gwr (a_T = 0.95)": ("gwr", {}),
    "gwr (a_T auto)": ("gwr", {"activity_threshold": "auto"}),
}
REGIMES = ("learn-then-score", "streaming")
STREAMS = ("UCI lap 4 + obstacles", "sim A+object", "sim A*")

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


def evaluate(
    models: Callable[[str], NoveltyModel],
    learn: NDArray[np.float64],
    tests: dict[str, tuple[NDArray[np.float64], NDArray[np.bool_]]],
    config: str,
) -> dict[Key, float]:
    """AUROC of every readout, test stream and regime for one configuration and seed."""
    out: dict[Key, float] = {}
    for novelty in NOVELTY_READOUTS:
        m = models(novelty)
        m.process(learn, forget=False)
        for stream, (X, y) in tests.items():
            out[config, novelty, stream, "learn-then-score"] = auroc(m.score(X), y)
            out[config, novelty, stream, "streaming"] = auroc(m.copy().process(X, forget=False), y)
    return out


#: Test stream -> scenario of :mod:`habsom.evaluation.scenarios` (the project's one
#: definition of each: learning phase, test phase, labels).
SCENARIO_OF = {STREAMS[0]: "uci", STREAMS[1]: "object", STREAMS[2]: "door"}


def one_seed(seed: int) -> dict[Key, float]:
    """Every configuration, readout, stream and regime for scenario seed ``seed``."""
    warnings.simplefilter("ignore", CapacityWarning)
    out: dict[Key, float] = {}
    for stream, key in SCENARIO_OF.items():
        sc = build_scenario(key, seed)
        for config in CONFIGS:
            models = partial(make, config, sc.learn.shape[1], seed)
            out |= evaluate(models, sc.learn, {stream: (sc.test, sc.labels)}, config)
    return out


#: The two label-free calibration rules compared by :func:`growth` (window, quantile).
RULES = {"median of the first 50": (50, 0.5), "90% quantile of the first 200 (default)": (200, 0.9)}


def _parts(sc: Scenario) -> list[NDArray[np.float64]]:
    """The learning phase of ``sc`` cut into its runs (laps, passes)."""
    bounds = [*sc.learn_segments, len(sc.learn)]
    return [sc.learn[lo:hi] for lo, hi in itertools.pairwise(bounds)]


def growth(seed: int = 0) -> str:
    """Label-free diagnostics: GWR nodes added per lap (UCI) and per pass (simulator, A),
    for a_T = 0.95 and for each calibration rule of a_T = "auto" (learning phases only: no
    test data, no labels)."""
    warnings.simplefilter("ignore", CapacityWarning)
    data = {"UCI": build_scenario("uci", seed), "sim A": build_scenario("object", seed)}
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
    for label, sc in data.items():
        for name, params in configs.items():
            g = GrowingNoveltyFilter(sc.learn.shape[1], seed=seed, **params)
            added = []
            for part in _parts(sc):
                before = g.insertions
                g.process(part, forget=False)
                added.append(g.insertions - before)
            a_t = g.activity_threshold
            lines.append(
                f"| {label} | {name} (= {a_t:.3g}) | {', '.join(map(str, added))} | {g.n_nodes} |"
            )
    for label, sc in data.items():
        d = np.linalg.norm(np.diff(sc.learn, axis=0), axis=1)
        lines.append(
            f"\n{label}: distance between consecutive learning scans, median {np.median(d):.3f}, "
            f"median of the first 49 {np.median(d[:49]):.3f}"
        )
    return "\n".join(lines)


def figure(path: Path, seed: int) -> None:
    """UCI lap 4 with obstacles, seed ``seed``: the paper's readout and the GWR's combined one,
    learning then scoring, the obstacle scans shaded."""
    from habsom.viz.figures import pyplot, save_figure

    warnings.simplefilter("ignore", CapacityWarning)
    sc = build_scenario("uci", seed)
    y = sc.labels
    rows = [
        ("som (paper defaults)", "efficacy", "the paper's filter and readout (efficacy)"),
        ("gwr (a_T auto)", "combined", "GWR, a_T auto, combined readout"),
    ]
    plt = pyplot()
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 4.6), sharex=True)
    t = np.arange(len(y)) / 9.0
    for ax, (config, novelty, title) in zip(axes, rows, strict=True):
        m = make(config, sc.learn.shape[1], seed, novelty)
        m.process(sc.learn, forget=False)
        score = m.score(sc.test)
        edges = np.diff(np.concatenate([[0], y.astype(int), [0]]))
        for lo, hi in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            ax.axvspan(lo / 9.0, hi / 9.0, color="C3", alpha=0.2, lw=0)
        ax.plot(t, score, lw=0.7, color="C0")
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("novelty")
        ax.set_title(f"{title}: AUROC {auroc(score, y):.3f}", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time in lap 4 (s, 9 Hz); shaded: scans an added obstacle changed")
    fig.suptitle(
        f"UCI wall-following robot, lap 4 after learning laps 1-3 (seed {seed})", fontsize=10
    )
    fig.tight_layout()
    save_figure(fig, path)


def _nn_distance(learn: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance of each row of ``X`` to its nearest learning scan (exact, brute force)."""
    out = np.empty(len(X))
    sq = (learn**2).sum(axis=1)
    for lo in range(0, len(X), 512):
        B = X[lo : lo + 512]
        d2 = sq[None, :] - 2.0 * B @ learn.T + (B**2).sum(axis=1)[:, None]
        out[lo : lo + 512] = np.sqrt(np.maximum(d2.min(axis=1), 0.0))
    return out


def node_scales(m: GrowingNoveltyFilter, learn: NDArray[np.float64]) -> NDArray[np.float64]:
    """The per-node scale of docs/gwr.md, indexed by node id: the median winner distance of
    the learning scans each node wins in a read-only pass (5 or more), else the global scale."""
    tr = m.trace(learn, learn=False)
    sigma = np.full(m.params.max_nodes, float(m.scale or np.nan))
    for i in np.unique(tr.winners):
        d = tr.distance[tr.winners == i]
        if d.size >= 5 and np.median(d) > 0:
            sigma[i] = np.median(d)
    return sigma


def _nn_streaming(
    learn: NDArray[np.float64], X: NDArray[np.float64], nn: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance of each test scan to its nearest earlier scan, learning or test (``nn``: to
    the learning scans): what scoring while learning could at best see."""
    out = nn.copy()
    for i in range(1, len(X)):
        out[i] = min(out[i], float(np.sqrt(((X[:i] - X[i]) ** 2).sum(axis=1).min())))
    return out


def diagnose(seed: int) -> dict[str, dict[str, float]]:
    """Why the readouts miss, for scenario seed ``seed`` (learning then scoring, GWR a_T
    auto and 0.95): per scenario, what the labels look like in distance terms.

    ``nn``: distance of a test scan to its nearest *learning scan* (every scan kept, the
    finest map any model could hold): its AUROC bounds what a winner-distance readout can
    reach on these labels. ``D``: the GWR winner's distance (the mismatch readout ranks as
    it does). ``nn while learning``: the same to every earlier scan, test scans included (the
    bound when scoring while learning). ``change``: (UCI) how far the obstacle moved the
    scan in input space; ``hidden``: positives nearer a learning scan than the plain scans'
    90% quantile of ``nn``."""
    warnings.simplefilter("ignore", CapacityWarning)
    out: dict[str, dict[str, float]] = {}
    for stream, key in SCENARIO_OF.items():
        sc = build_scenario(key, seed)
        y = sc.labels
        nn = _nn_distance(sc.learn, sc.test)
        row: dict[str, float] = {
            "positives": float(y.mean()),
            "nn AUROC": auroc(nn, y),
            "nn median, plain": float(np.median(nn[~y])),
            "nn median, novel": float(np.median(nn[y])),
            "novel with nn below the plain 90% quantile": float(
                np.mean(nn[y] < np.quantile(nn[~y], 0.9))
            ),
        }
        row["nn while learning AUROC"] = auroc(_nn_streaming(sc.learn, sc.test, nn), y)
        if key == "uci":
            clean = sc.twin  # lap 4 as the robot saw it, before the obstacles were added
            assert clean is not None
            change = np.linalg.norm(sc.test - clean, axis=1)
            changed = np.sum(sc.test != clean, axis=1)
            hidden = y & (nn < np.quantile(nn[~y], 0.9))
            row["novel with change < plain nn median"] = float(
                np.mean(change[y] < np.median(nn[~y]))
            )
            ends = np.zeros(len(y), dtype=bool)  # first or last fifth of a run of positives
            for lo, hi in sc.events(merge=1):
                r = np.arange(hi - lo) / max(hi - lo - 1, 1)
                ends[lo:hi] = (r < 0.2) | (r > 0.8)
            for name, sel in (("hidden", hidden), ("other", y & ~hidden)):
                row[f"novel {name}: change median"] = float(np.median(change[sel]))
                row[f"novel {name}: inputs changed, median"] = float(np.median(changed[sel]))
                row[f"novel {name}: at the ends of their run"] = float(np.mean(ends[sel]))
        for config in ("gwr (a_T = 0.95)", "gwr (a_T auto)"):
            params = CONFIGS[config][1]
            m = GrowingNoveltyFilter(sc.learn.shape[1], seed=seed, novelty="combined", **params)
            m.process(sc.learn, forget=False)
            tr = m.trace(sc.test, learn=False)
            tag = "auto" if "auto" in config else "0.95"
            e = tr.efficacy
            row[f"{tag}: nodes"] = float(m.n_nodes)
            row[f"{tag}: a_T"] = float(m.activity_threshold or np.nan)
            row[f"{tag}: scale"] = float(m.scale or np.nan)
            row[f"{tag}: D AUROC"] = auroc(tr.distance, y)
            row[f"{tag}: D median, plain"] = float(np.median(tr.distance[~y]))
            row[f"{tag}: D median, novel"] = float(np.median(tr.distance[y]))
            row[f"{tag}: plain with h_s > 0.5"] = float(np.mean(e[~y] > 0.5))
            row[f"{tag}: combined AUROC"] = auroc(tr.novelty, y)
            sigma = node_scales(m, sc.learn)
            local = 1.0 - np.exp(-tr.distance / sigma[tr.winners])
            floor = m.params.y0 - 1.0 / m.params.alpha
            e = np.clip((tr.efficacy - floor) / (m.params.y0 - floor), 0.0, 1.0)
            row[f"{tag}: per-node scale, mismatch AUROC"] = auroc(local, y)
            row[f"{tag}: per-node scale, combined AUROC"] = auroc(1 - (1 - local) * (1 - e), y)
        out[stream] = row
    return out


def diagnosis_table(per_seed: list[dict[str, dict[str, float]]]) -> str:
    """Medians over seeds of :func:`diagnose`, one column per scenario."""
    streams = list(per_seed[0])
    keys = list(dict.fromkeys(k for q in per_seed for s in streams for k in q[s]))
    lines = ["| quantity | " + " | ".join(streams) + " |", "|---|" + "---:|" * len(streams)]
    for k in keys:
        cells = []
        for s in streams:
            v = np.array([q[s].get(k, np.nan) for q in per_seed])
            v = v[~np.isnan(v)]
            cells.append(f"{np.median(v):.3g}" if v.size else "-")
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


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


#: The aim for the ``combined`` readout, per regime (median AUROC over seeds).
AIM = {"learn-then-score": 0.96, "streaming": 0.92}


def verdicts(per_seed: list[dict[Key, float]]) -> str:
    """Whether each model's ``combined`` readout meets the aim on each stream, beside the
    paper's readout (the SOM's efficacy)."""

    def med(config: str, novelty: str, s: str, r: str) -> float:
        return float(np.nanmedian([q[config, novelty, s, r] for q in per_seed]))

    lines = []
    for s in STREAMS:
        for r, aim in AIM.items():
            cells = []
            for c in CONFIGS:
                v = med(c, "combined", s, r)
                cells.append(f"{c} {v:.3f} {'met' if v >= aim else 'NOT met'}")
            paper = med("som (paper defaults)", "efficacy", s, r)
            lines.append(
                f"- {s}, {r} (aim: combined >= {aim}): {'; '.join(cells)}; "
                f"the paper's readout {paper:.3f}"
            )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--growth", action="store_true", help="only the label-free growth diagnostics (seed 0)"
    )
    ap.add_argument(
        "--diagnose",
        action="store_true",
        help="only the diagnostics of the misses (distances of novel and plain scans)",
    )
    ap.add_argument("--figure", type=Path, help="also draw UCI lap 4 of seed 0 into this PNG")
    args = ap.parse_args()
    if args.figure is not None:
        figure(args.figure, 0)
    if args.growth:
        print(growth())
        return
    if args.diagnose:
        with ProcessPoolExecutor(args.workers) as pool:
            diag = list(pool.map(diagnose, range(args.seeds)))
        print(f"Medians over {args.seeds} seeds, learning then scoring\n")
        print(diagnosis_table(diag))
        return
    with ProcessPoolExecutor(args.workers) as pool:
        per_seed = list(pool.map(one_seed, range(args.seeds)))
    print(f"Median AUROC over {args.seeds} seeds (scenarios {', '.join(SCENARIO_OF.values())})\n")
    print(table(per_seed))
    print()
    print(verdicts(per_seed))


if __name__ == "__main__":
    main()
