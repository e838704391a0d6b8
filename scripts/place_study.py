"""Novelty at this place: the place readouts' AUROC on the benchmark's change scenarios.

Run: ``python scripts/place_study.py [--seeds 3] [--scenarios door-closes,object-gone,door,object]
[--tolerances] [--per visit|scan]``. Each scenario (:func:`habsom.evaluation.scenarios.build_scenario`, seeds
``0 .. seeds-1``) is run under learn-then-score (fit the learning phase, score the test
phase frozen) and streaming (each scan of the learning then the test phase scored, then
learned), as the benchmark's runner does; the table gives the mean AUROC over the seeds of:

- ``gwr-range``: habsom's scan readout default (context-free);
- ``gwr-range-place``: the place-aware default (:data:`~habsom.core.place_novelty.PLACE_PRESET`,
  ``"noisy-or"``), and ``gwr-place`` its place readout alone (``"place"``);
- the ``"max"`` and ``"missing"`` combinations of the same place-aware model;
- ``nearest-neighbour``: the distance to the nearest learning scan (today's ceiling), and
  ``nearest-neighbour-place``: to the nearest learning scan taken within 0.5 m of the same
  place (the place ceiling).

Place keys are the metres since the first scan of each run (pass) of the phase, from the
scenario's positions. The ``drift`` columns score the test phase with its keys scaled by
1.05 (5% odometry drift), the learning phase's kept. ``--tolerances`` prints instead the
place-aware default's learn-then-score AUROC with the automatic tolerance (4 times the
median spacing of the first learning scans' keys: 0.4 m here) beside fixed ones.
``--per scan`` runs the place memories with their synapses stepped at every learning scan
instead of once a visit (``PlaceParams.per``; the default ``visit``).
Nothing is tuned on the labels.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.place import PlaceMemory
from habsom.core.place_novelty import PlaceNovelty
from habsom.evaluation.detectors import make_detector, place_preset_model
from habsom.evaluation.metrics import auroc
from habsom.evaluation.scenarios import Scenario, build_scenario

SCENARIOS = ("door-closes", "object-gone", "door", "object")
DRIFT = 1.05
#: Row name -> (detector, combination or None for the detector's own).
ROWS: dict[str, tuple[str, str | None]] = {
    "gwr-range": ("gwr-range", None),
    "gwr-range-place": ("gwr-range-place", None),
    "gwr-place": ("gwr-place", None),
    "place-max": ("gwr-range-place", "max"),
    "place-missing": ("gwr-range-place", "missing"),
    "nearest-neighbour": ("nearest-neighbour", None),
    "nearest-neighbour-place": ("nearest-neighbour-place", None),
}
Array = NDArray[np.float64]
#: What the place memories' synapses count (``--per``).
PER = {"per": "visit"}


def run_metres(position: Array, starts: tuple[int, ...]) -> Array:
    """Metres since the first scan of each run."""
    out = np.array(position, dtype=np.float64)
    for a, b in itertools.pairwise([*starts, len(out)]):
        out[a:b] -= position[a]
    return out


def places(sc: Scenario) -> tuple[Array, Array]:
    """The learning and the test phase's place keys."""
    assert sc.learn_position is not None
    return run_metres(sc.learn_position, sc.learn_segments), run_metres(sc.position, sc.segments)


def _detector(row: str, seed: int, dim: int) -> Any:
    name, how = ROWS[row]
    det: Any = make_detector(name, seed, dim)
    if how is not None:
        det.combine = how
    if hasattr(det, "_paired"):  # a place detector: its memory made with --per
        paired = det._paired

        def with_per(d: int) -> PlaceNovelty:
            pn: PlaceNovelty = paired(d)
            pn.memory = PlaceMemory.for_model(pn.model, per=PER["per"])
            return pn

        det._paired = with_per
    return det


def scores(row: str, sc: Scenario, protocol: str, drift: float) -> Array:
    """One row's scores of the test phase."""
    lp, tp = places(sc)
    uses_place = getattr(_detector(row, 0, sc.learn.shape[1]), "uses_place", False)
    det = _detector(row, sc.seed, sc.learn.shape[1])
    kw: dict[str, Any] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if protocol == "learn-then-score":
            if uses_place:
                det.fit(sc.learn, place=lp)
                kw = {"place": tp * drift}
            else:
                det.fit(sc.learn)
            return np.asarray(det.score(sc.test, **kw), dtype=np.float64)
        X = np.concatenate([sc.learn, sc.test])
        if uses_place:
            kw = {"place": np.concatenate([lp, tp * drift])}
        return np.asarray(det.stream(X, **kw), dtype=np.float64)[len(sc.learn) :]


def table(seeds: int, names: list[str]) -> str:
    """The study's table (module docstring)."""
    built = {(n, s): build_scenario(n, s) for n in names for s in range(seeds)}
    cols = [
        (n, p, d) for n in names for p in ("learn-then-score", "streaming") for d in (1.0, DRIFT)
    ]
    head = ["detector"] + [
        f"{n} {'LtS' if p == 'learn-then-score' else 'str'}{' drift' if d != 1.0 else ''}"
        for n, p, d in cols
    ]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * len(cols)]
    for row in ROWS:
        cells = [row]
        for n, p, d in cols:
            if d != 1.0 and ROWS[row][0] in ("gwr-range", "nearest-neighbour"):
                cells.append("")  # context-free: drift changes nothing
                continue
            vals = [auroc(built[n, s].labels, scores(row, built[n, s], p, d)) for s in range(seeds)]
            cells.append(f"{np.mean(vals):.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def tolerances(seeds: int, names: list[str]) -> str:
    """The place-aware default's learn-then-score AUROC (no drift; drift) by tolerance."""
    tols: list[Any] = ["auto", 0.1, 0.2, 0.4, 0.8]
    lines = [
        "| tolerance | " + " | ".join(f"{n} | {n} drift" for n in names) + " |",
        "|---|" + "---:|" * (2 * len(names)),
    ]
    built = {(n, s): build_scenario(n, s) for n in names for s in range(seeds)}
    for tol in tols:
        cells = [str(tol)]
        for n in names:
            for d in (1.0, DRIFT):
                vals = []
                for s in range(seeds):
                    sc = built[n, s]
                    lp, tp = places(sc)
                    model = place_preset_model(sc.learn.shape[1], s)
                    pn = PlaceNovelty(model, tolerance=tol, per=PER["per"])
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        pn.fit(sc.learn, lp)
                    vals.append(auroc(sc.labels, pn.score(sc.test, tp * d)))
                cells.append(f"{np.mean(vals):.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--tolerances", action="store_true")
    ap.add_argument("--per", choices=("visit", "scan"), default="visit")
    args = ap.parse_args(argv)
    PER["per"] = args.per
    names = [n for n in args.scenarios.split(",") if n]
    print((tolerances if args.tolerances else table)(args.seeds, names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
