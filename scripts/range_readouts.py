"""Every habsom readout's AUROC on the benchmark's range scenarios, both protocols.

Run: ``python scripts/range_readouts.py [--seeds 3] [--scenarios uci,door,object,laser]
[--data DIR]``. Each habsom detector of the benchmark (``habsom benchmark``'s list, so every
readout the models offer) runs each scenario under learn-then-score (fit the learning phase,
score the test phase frozen) and streaming (each scan scored, then learned), as the
benchmark's runner does; the table gives the median AUROC over the seeds, one row a
detector, and the mean of its row. Nothing is tuned on the labels.
"""

from __future__ import annotations

import argparse
import sys
import warnings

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


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--scenarios", default="uci,door,object,laser")
    ap.add_argument("--data", default="data")
    args = ap.parse_args(argv)
    names = [n for n, d in DETECTORS.items() if d.family == "habsom"]
    cells = [(s, p) for s in args.scenarios.split(",") for p in PROTOCOLS]
    table: dict[str, dict[tuple[str, str], list[float]]] = {n: {} for n in names}
    for scenario in args.scenarios.split(","):
        for seed in range(args.seeds):
            sc = build_scenario(scenario, seed, data=args.data)
            for name in names:
                for protocol in PROTOCOLS:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        s = _scores(name, seed, sc.learn, sc.test, protocol)
                    table[name].setdefault((scenario, protocol), []).append(auroc(sc.labels, s))
    head = "".join(f"{s[:6]:>8}{'-lts' if p[0] == 'l' else '-str'}" for s, p in cells)
    print(f"median AUROC over seeds 0-{args.seeds - 1}\n{'detector':22}{head}    mean")
    for name in names:
        row = [float(np.median(table[name][c])) for c in cells]
        print(f"{name:22}" + "".join(f"{v:12.3f}" for v in row) + f"{np.mean(row):8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
