"""Every habsom readout's AUROC on the benchmark's range scenarios, both protocols.

Run: ``python scripts/range_readouts.py [--seeds 3] [--scenarios uci,door,object,laser]
[--data DIR] [--forms]``. Each habsom detector of the benchmark (``habsom benchmark``'s list,
so every readout the models offer) runs each scenario under learn-then-score (fit the learning
phase, score the test phase frozen) and streaming (each scan scored, then learned), as the
benchmark's runner does; the table gives the median AUROC over the seeds, one row a
detector, and the mean of its row. Nothing is tuned on the labels.

``--forms`` prints instead the ways of combining the two sides that were weighed for
``"range"``, each computed from the same residuals and per-input scales a ``"range"`` model
reads (scan by scan, before each update): ``l1`` the mean of both sides' scaled parts,
``max-of-sides`` the larger side's mean (``"range"``), ``rms-of-sides`` the larger side's root
mean square, ``top3`` the mean of the three largest scaled parts of either side, beside
``euclid``, the unscaled Euclidean residual (what ``"mismatch"`` ranks by), and ``unscaled``,
``max-of-sides`` with every scale 1.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any

import numpy as np

from habsom.evaluation.detectors import DETECTORS, make_detector
from habsom.evaluation.metrics import auroc
from habsom.evaluation.scenarios import build_scenario

PROTOCOLS = ("learn-then-score", "streaming")


def _scores(name: str, seed: int, learn: np.ndarray, test: np.ndarray, protocol: str) -> np.ndarray:
    det = make_detector(name, seed, learn.shape[1])
    if protocol == "learn-then-score":
        det.fit(learn)
        return np.asarray(det.score(test))
    return np.asarray(det.stream(np.concatenate([learn, test])))[len(learn) :]


def _residuals(
    model: str, seed: int, learn: np.ndarray, test: np.ndarray, protocol: str
) -> tuple[np.ndarray, np.ndarray]:
    """Each test scan's residual to its winner and the per-input scales it was read with."""
    from habsom.models.registry import make_model

    m: Any = make_model(model, learn.shape[1], seed=seed, novelty="range")
    stream = protocol == "streaming"
    if not stream:
        m.process(learn, forget=False)
    else:
        for x in learn:
            m.step(x)
    R, S = np.empty_like(test), np.empty_like(test)
    for t, x in enumerate(test):
        m.step(x, learn=False)
        w = m.weights.reshape(-1, m.dim)
        ids = getattr(m, "node_ids", np.arange(len(w)))
        R[t] = x - w[np.searchsorted(ids, m.last_winner)]
        S[t] = m.residual_scale
        if stream:
            m.step(x)
    return R, S


def _forms(R: np.ndarray, S: np.ndarray) -> dict[str, np.ndarray]:
    a, b = np.maximum(R, 0) / S, np.maximum(-R, 0) / S
    both = np.concatenate([a, b], axis=1)
    return {
        "euclid": np.sqrt((R**2).sum(1)),
        "unscaled": np.maximum(np.maximum(R, 0).mean(1), np.maximum(-R, 0).mean(1)),
        "l1": (a + b).mean(1),
        "max-of-sides": np.maximum(a.mean(1), b.mean(1)),
        "rms-of-sides": np.maximum(np.sqrt((a**2).mean(1)), np.sqrt((b**2).mean(1))),
        "top3": np.sort(both, axis=1)[:, -3:].mean(1),
    }


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--scenarios", default="uci,door,object,laser")
    ap.add_argument("--data", default="data")
    ap.add_argument("--forms", action="store_true", help="the ways of combining both sides")
    args = ap.parse_args(argv)
    names = [n for n, d in DETECTORS.items() if d.family == "habsom"]
    cells = [(s, p) for s in args.scenarios.split(",") for p in PROTOCOLS]
    table: dict[str, dict[tuple[str, str], list[float]]] = {}
    warnings.simplefilter("ignore")  # a full GWR says so, no more
    for scenario in args.scenarios.split(","):
        for seed in range(args.seeds):
            sc = build_scenario(scenario, seed, data=args.data)
            for protocol in PROTOCOLS:
                if args.forms:
                    got = {
                        f"{model}-{form}": v
                        for model in ("som", "gwr")
                        for form, v in _forms(
                            *_residuals(model, seed, sc.learn, sc.test, protocol)
                        ).items()
                    }
                else:
                    got = {n: _scores(n, seed, sc.learn, sc.test, protocol) for n in names}
                for name, s in got.items():
                    cell = table.setdefault(name, {}).setdefault((scenario, protocol), [])
                    cell.append(auroc(sc.labels, s))
    head = "".join(f"{s[:6]:>8}{'-lts' if p[0] == 'l' else '-str'}" for s, p in cells)
    print(f"median AUROC over seeds 0-{args.seeds - 1}\n{'detector':22}{head}    mean")
    for name in table:
        row = [float(np.median(table[name][c])) for c in cells]
        print(f"{name:22}" + "".join(f"{v:12.3f}" for v in row) + f"{np.mean(row):8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
