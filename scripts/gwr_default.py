"""The GWR's default insertion threshold: a_T = 0.95 (the paper's) against ``"auto"``.

On every labelled scenario of :mod:`habsom.evaluation.scenarios` (the real UCI sonars and
the real laser bag with obstacles injected, and the simulator's three), for both settings
and every readout: the nodes after learning and after streaming the test phase, how many
seeds filled the network (a :class:`~habsom.models.gwr.CapacityWarning`), and the median
AUROC learning then scoring and streaming, as in ``scripts/gwr_detection.py``. The table
printed is quoted in docs/gwr.md (why the default is 0.95).

Run: ``.venv/bin/python scripts/gwr_default.py --seeds 5`` (about two minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import roc_auc_score

from habsom.core.protocol import NOVELTY_READOUTS
from habsom.evaluation.errors import ScenarioUnavailableError
from habsom.evaluation.scenarios import SCENARIOS, build_scenario
from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter

SETTINGS: tuple[float | str, ...] = (0.95, "auto")


def _run(g: GrowingNoveltyFilter, X: NDArray[np.float64], learn: bool) -> tuple[Any, bool]:
    """Present ``X`` (learning, forgetting off, or scoring); whether the network filled."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", CapacityWarning)
        out = g.process(X, forget=False) if learn else g.score(X)
    return out, any(issubclass(w.category, CapacityWarning) for w in seen)


def one(name: str, seed: int, a_t: float | str, novelty: str) -> tuple[float, ...]:
    """Nodes, filled, nodes streaming, filled streaming, AUROC learn-then-score, streaming."""
    sc = build_scenario(name, seed)
    g = GrowingNoveltyFilter(sc.learn.shape[1], seed=seed, novelty=novelty, activity_threshold=a_t)
    _, full = _run(g, sc.learn, learn=True)
    nodes = g.n_nodes
    scored, _ = _run(g, sc.test, learn=False)
    streaming = g.copy()
    streamed, full_streaming = _run(streaming, sc.test, learn=True)
    return (
        nodes,
        full,
        streaming.n_nodes,
        full or full_streaming,
        roc_auc_score(sc.labels, scored),
        roc_auc_score(sc.labels, streamed),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print(
        "| scenario | a_T | readout | nodes | filled | nodes, streaming | filled, streaming"
        " | AUROC learn-then-score | AUROC streaming |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    for name in SCENARIOS:
        for a_t in SETTINGS:
            for novelty in NOVELTY_READOUTS:
                try:
                    rows = np.array([one(name, s, a_t, novelty) for s in range(args.seeds)])
                except ScenarioUnavailableError as err:
                    print(f"| {name} | skipped: {err} |")
                    break
                med = np.median(rows, axis=0)
                print(
                    f"| {name} | {a_t} | {novelty} | {med[0]:.0f} | {int(rows[:, 1].sum())}"
                    f"/{len(rows)} | {med[2]:.0f} | {int(rows[:, 3].sum())}/{len(rows)}"
                    f" | {med[4]:.3f} | {med[5]:.3f} |"
                )


if __name__ == "__main__":
    main()
