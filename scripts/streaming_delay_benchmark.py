"""Study: delayed learning for habsom's detection preset, under ``habsom benchmark``'s streaming.

Registers, beside the preset's detector (``gwr-range``: a GWR read by the range readout),
the same detector streaming with :class:`habsom.pipeline.delayed.DelayedLearning` in each
form and delay (``gwr-range-defer5``: the deferral, 5 presentations), runs the benchmark's
streaming protocol on every scenario (:func:`habsom.evaluation.runner.run_benchmark`: the
learning phase, then the test phase, each scan scored, then learned, forgetting on) and
prints, per detector, the median AUROC over seeds on each scenario, the median over the
scenarios (the benchmark's rank), and the events found at the false-alarm budget (the
benchmark's event headline: the mean share over the scenarios, and the events found, summed).

The trade-off, how soon the new box of the ``object`` scenario reads familiar (novelty at
or below the benchmark's alarm threshold, the 0.99 quantile of the learning phase's
calibration scores: no labels), for each event of the test phase that raises an alarm:
*passing*, the scans of the stream from the event's first alarm until the novelty falls to
the threshold, and the metres of route they span; *staying*, the event's most novel scan
presented again and again to the model as the stream left it at the event's start (a robot
that stops by the box), the presentations until its novelty falls to the threshold; medians
over the events and seeds. The learn-then-score protocol is not run: the delay is an option
of a stream, and a delayed detector's ``fit`` and ``score`` are the plain detector's.

Run: ``PYTHONPATH=src .venv/bin/python scripts/streaming_delay_benchmark.py`` (about 2 CPU
minutes); quoted in docs/streaming.md.
"""

from __future__ import annotations

import argparse
import itertools
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from habsom.evaluation.detectors import DETECTORS, delayed_detector
from habsom.evaluation.metrics import threshold
from habsom.evaluation.runner import Config, Row, run_benchmark
from habsom.evaluation.scenarios import SCENARIOS, build_scenario
from habsom.models.registry import make_model
from habsom.pipeline.delayed import with_delay

#: The detector studied (the ``detect`` preset's model and readout).
BASE = ("gwr", "range")
FORMS = ("rolling", "block", "hold", "defer")
DELAYS = (2, 5, 10, 20)
QUANTILE = 0.99  # the benchmark's alarm threshold
PROBE_CAP = 200  # most presentations of a staying probe


def register(forms: tuple[str, ...], delays: tuple[int, ...]) -> dict[str, tuple[str | None, int]]:
    """The plain detector and its delayed variants, registered with the benchmark: name ->
    (form, delay), ``(None, 0)`` for the plain detector."""
    names: dict[str, tuple[str | None, int]] = {"-".join(BASE): (None, 0)}
    for form in forms:
        for delay in delays:
            spec = delayed_detector(*BASE, form, delay)
            DETECTORS.setdefault(spec.name, spec)
            names[spec.name] = (form, delay)
    return names


@dataclass
class Familiar:
    """How soon the new box of ``object`` reads familiar, for one detector."""

    passing: list[tuple[int, float]] = field(default_factory=list)  # (scans, metres)
    staying: list[int] = field(default_factory=list)  # presentations

    def cells(self) -> list[str]:
        k = [float(p[0]) for p in self.passing]
        m = [p[1] for p in self.passing]
        return [
            f"{_med(k):g} ({_med(m):.2f} m)" if k else "-",
            f"{_med([float(x) for x in self.staying]):g}" if self.staying else "-",
        ]


def _med(xs: list[float]) -> float:
    return float(np.median(xs))


def familiar(variants: dict[str, tuple[str | None, int]], seeds: int) -> dict[str, Familiar]:
    """Per detector, on ``object``, each event of the test phase that raises an alarm
    (novelty above the benchmark's threshold): *passing*, the scans of the stream from its
    first alarm until the novelty falls to the threshold, and the metres they span;
    *staying*, its most novel scan presented again and again to the model as the stream
    left it at the event's start (a robot that stops by the box), the presentations until
    its novelty falls to the threshold (at most ``PROBE_CAP``)."""
    out = {name: Familiar() for name in variants}
    for seed in range(seeds):
        sc = build_scenario("object", seed)
        n, step, events = len(sc.learn), sc.steps("test"), sc.events()
        cuts = [n, *(n + a for a, _ in events), n + len(sc.test)]
        X = np.concatenate([sc.learn, sc.test])
        for name, (form, delay) in variants.items():
            m = with_delay(make_model(BASE[0], X.shape[1], seed=seed, novelty=BASE[1]), delay, form)
            parts, at = [m.process(X[:n], learn=True, forget=True)], {}
            for lo, hi in itertools.pairwise(cuts):
                at[lo - n] = m.copy()  # the model as the stream left it at an event's start
                parts.append(m.process(X[lo:hi], learn=True, forget=True))
            s = np.concatenate(parts)
            thr = threshold(s[sc.calibration_start : n], QUANTILE)
            test = s[n:]
            for a, b in events:
                above = np.flatnonzero(test[a:b] > thr)
                if not len(above):
                    continue  # no alarm: nothing to become familiar
                first = a + int(above[0])
                below = np.flatnonzero(test[first:] <= thr)
                k = int(below[0]) if len(below) else len(test) - first
                out[name].passing.append((k, float(step[first : first + k].sum())))
                probe, stay = sc.test[a + int(np.argmax(test[a:b]))], at[a]
                count = next((i for i in range(PROBE_CAP) if stay.step(probe) <= thr), PROBE_CAP)
                out[name].staying.append(count)
    return out


def _median(rows: list[Row], attr: str) -> float:
    xs = [getattr(r, attr) for r in rows if r.status == "ok" and getattr(r, attr) is not None]
    return float(np.median(xs)) if xs else float("nan")


def table(rows: list[Row], names: list[str], scenarios: list[str], fam: dict[str, Familiar]) -> str:
    """The markdown table (see the module's text)."""
    head = ["detector", *scenarios, "median", "events found"]
    head += ["familiar passing", "familiar staying"] if fam else []
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for name in names:
        mine = [r for r in rows if r.detector == name]
        by = {s: [r for r in mine if r.scenario == s] for s in scenarios}
        au = [_median(by[s], "auroc") for s in scenarios]
        share = [_median(by[s], "budget_detected") for s in scenarios]
        found = sum(_median(by[s], "budget_found") for s in scenarios)
        cells = [name, *(f"{a:.3f}" for a in au), f"**{np.median(au):.3f}**"]
        cells += [f"{np.mean(share):.0%} ({found:g})"]
        cells += fam[name].cells() if fam else []
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated")
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1")
    ap.add_argument("--forms", default=",".join(FORMS), help="comma-separated")
    ap.add_argument("--delays", default=",".join(map(str, DELAYS)), help="comma-separated")
    ap.add_argument("--out", help="also write the benchmark's rows here (benchmark.json)")
    args = ap.parse_args()
    scenarios = args.scenarios.split(",")
    forms = tuple(args.forms.split(","))
    variants = register(forms, tuple(int(d) for d in args.delays.split(",")))
    names = list(variants)
    t0 = time.process_time()
    cfg = Config(
        seeds=args.seeds,
        detectors=tuple(names),
        scenarios=tuple(scenarios),
        protocols=("streaming",),
        memory=False,
        budget_s=120.0,
    )
    result = run_benchmark(
        cfg, progress=lambda done, n, what: print(f"{done}/{n} {what}", flush=True)
    )
    if args.out:
        from pathlib import Path

        from habsom.evaluation.runner import encode_benchmark

        Path(args.out).write_bytes(encode_benchmark(result.benchmark))
    with warnings.catch_warnings():  # a GWR at capacity says so, and keeps working
        warnings.simplefilter("ignore")
        fam = familiar(variants, args.seeds) if "object" in scenarios else {}
    print()
    print(table(result.benchmark.rows, names, scenarios, fam))
    if fam:
        counted = sorted({len(f.staying) for f in fam.values()})
        print(f"\nfamiliarity: medians over {'/'.join(map(str, counted))} events of object")
    print(f"\n{time.process_time() - t0:.0f} CPU s")


if __name__ == "__main__":
    main()
