"""Study: delayed learning under the benchmark's streaming protocol, beside the plain stream.

Streams each scenario of ``habsom benchmark`` (the learning phase, then the test phase, each
scan scored, then learned) through :class:`habsom.pipeline.delayed.DelayedLearning` in each
form and delay, for the SOM and the GWR with the readouts ``mismatch`` and ``combined``, and
prints the test phase's AUROC (median over seeds) beside the plain stream (delay 0) and the
learn-then-score figure. ``familiar after`` is the trade-off: a new scan, the most novel of
an event of the test phase, is shown again and again to the model as it is after the
learning phase; it counts the presentations until its novelty falls to the alarm threshold
(the benchmark's: the 0.99 quantile of the learning phase's calibration scores, no labels),
the median over the events (at most 10 a scenario), scenarios and seeds whose scan raised an
alarm at first.

Run: ``PYTHONPATH=src .venv/bin/python scripts/streaming_delay.py`` (about 90 CPU seconds);
quoted in docs/streaming.md.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.evaluation.metrics import auroc, threshold
from habsom.evaluation.scenarios import SCENARIOS, Scenario, build_scenario
from habsom.models.registry import make_model
from habsom.pipeline.delayed import DelayedLearning

Array = NDArray[np.float64]

#: The variants streamed: a label, the form and the delay (``None``: learn-then-score).
VARIANTS: tuple[tuple[str, str, int | None], ...] = (
    ("learn-then-score", "rolling", None),
    ("plain stream", "rolling", 0),
    ("rolling 1", "rolling", 1),
    ("rolling 3", "rolling", 3),
    ("rolling 10", "rolling", 10),
    ("block 10", "block", 9),
    ("block 50", "block", 49),
    ("hold 5", "hold", 5),
    ("hold 20", "hold", 20),
    ("defer 5", "defer", 5),
    ("defer 20", "defer", 20),
    ("defer 50", "defer", 50),
)
DETECTORS = (("som", "mismatch"), ("som", "combined"), ("gwr", "mismatch"), ("gwr", "combined"))
PROBE_EVENTS = 10
PROBE_CAP = 200
QUANTILE = 0.99  # the benchmark's alarm threshold


@dataclass(frozen=True)
class Cell:
    """One detector, variant, scenario and seed: its AUROC and familiarity probes."""

    auroc: float
    familiar: tuple[int, ...]


def _model(
    model: str, readout: str, sc: Scenario, seed: int, form: str, delay: int
) -> DelayedLearning:
    inner = make_model(model, sc.learn.shape[1], seed=seed, novelty=readout)
    return DelayedLearning(inner, delay, form=form)


def _familiar(d: DelayedLearning, sc: Scenario, thr: float) -> tuple[int, ...]:
    """Presentations until each probe scan scores at most ``thr`` (``PROBE_CAP``: never)."""
    out = []
    for a, b in sc.events()[:PROBE_EVENTS]:
        probe = sc.test[a + int(np.argmax(d.score(sc.test[a:b])))]
        if d.score(probe[None])[0] <= thr:
            continue  # no alarm at first: nothing to become familiar
        m = d.copy()
        k = next((i for i in range(PROBE_CAP) if m.step(probe) <= thr), PROBE_CAP)
        out.append(k)
    return tuple(out)


def run_cell(model: str, readout: str, sc: Scenario, form: str, delay: int | None) -> Cell:
    """The AUROC of one variant on one scenario, and its familiarity probes."""
    if delay is None:
        m = make_model(model, sc.learn.shape[1], seed=sc.seed, novelty=readout)
        m.process(sc.learn, learn=True, forget=False)
        return Cell(auroc(sc.labels, m.score(sc.test)), ())
    d = _model(model, readout, sc, sc.seed, form, delay)
    learn = d.process(sc.learn, learn=True, forget=True)
    thr = threshold(learn[sc.calibration_start :], QUANTILE)
    familiar = _familiar(d, sc, thr)
    test = d.process(sc.test, learn=True, forget=True)
    return Cell(auroc(sc.labels, test), familiar)


def measure(
    scenarios: list[str], seeds: list[int], say: Callable[[str], None]
) -> dict[tuple[str, str, str], list[Cell]]:
    """Every cell: (detector, variant, scenario) -> one per seed."""
    out: dict[tuple[str, str, str], list[Cell]] = {}
    for name in scenarios:
        for seed in seeds:
            sc = build_scenario(name, seed)
            t0 = time.process_time()
            for model, readout in DETECTORS:
                for label, form, delay in VARIANTS:
                    cell = run_cell(model, readout, sc, form, delay)
                    out.setdefault((f"{model}-{readout}", label, name), []).append(cell)
            say(f"{name} seed {seed}: {time.process_time() - t0:.1f} CPU s")
    return out


def _median(xs: list[float]) -> float:
    return float(np.median(xs)) if xs else float("nan")


def table(cells: dict[tuple[str, str, str], list[Cell]], scenarios: list[str]) -> str:
    """The markdown table: AUROC per scenario, the mean, the change from the plain stream,
    and the familiarity."""
    head = ["detector", "variant", *scenarios, "mean", "Δ mean", "worst Δ", "familiar after"]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for model, readout in DETECTORS:
        det = f"{model}-{readout}"
        plain = [_median([c.auroc for c in cells[det, "plain stream", s]]) for s in scenarios]
        for label, _, delay in VARIANTS:
            med = [_median([c.auroc for c in cells[det, label, s]]) for s in scenarios]
            diff = [m - p for m, p in zip(med, plain, strict=True)]
            fam = [k for s in scenarios for c in cells[det, label, s] for k in c.familiar]
            row = [det, label, *(f"{m:.3f}" for m in med), f"{np.mean(med):.3f}"]
            if delay is None:
                row += ["", "", ""]
            else:
                f = _median([float(k) for k in fam])
                row += [f"{np.mean(diff):+.3f}", f"{min(diff):+.3f}", f"{f:g} ({len(fam)})"]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def summary(cells: dict[tuple[str, str, str], list[Cell]], scenarios: list[str]) -> str:
    """Per variant, over every detector and scenario: the mean and worst change from the
    plain stream, and the median familiarity."""
    lines = ["| variant | Δ mean | worst Δ | familiar after |", "|---|---:|---:|---:|"]
    for label, _, delay in VARIANTS:
        if delay is None:
            continue
        diff, fam = [], []
        for model, readout in DETECTORS:
            det = f"{model}-{readout}"
            for s in scenarios:
                p = _median([c.auroc for c in cells[det, "plain stream", s]])
                diff.append(_median([c.auroc for c in cells[det, label, s]]) - p)
                fam += [float(k) for c in cells[det, label, s] for k in c.familiar]
        lines.append(f"| {label} | {np.mean(diff):+.3f} | {min(diff):+.3f} | {_median(fam):g} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated")
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1")
    args = ap.parse_args()
    scenarios = args.scenarios.split(",")
    with warnings.catch_warnings():  # a GWR at capacity says so, and keeps working
        warnings.simplefilter("ignore")
        cells = measure(scenarios, list(range(args.seeds)), lambda s: print(s, flush=True))
    print()
    print(table(cells, scenarios))
    print()
    print(summary(cells, scenarios))


if __name__ == "__main__":
    main()
