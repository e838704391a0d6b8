"""Study: delayed learning for habsom's detection preset, under ``habsom benchmark``'s streaming.

Registers, beside the preset's detector (``gwr-range``: a GWR read by the range readout),
the same detector streaming with :class:`habsom.pipeline.delayed.DelayedLearning` in each
form and delay (``gwr-range-defer5``: the deferral, 5 presentations), runs the benchmark's
streaming protocol on every scenario (:func:`habsom.evaluation.runner.run_benchmark`: the
learning phase, then the test phase, each scan scored, then learned, forgetting on) and
prints, per detector, the median AUROC over seeds on each scenario, the median over the
scenarios (the benchmark's rank), and the events found at the false-alarm budget (the
benchmark's event headline: the mean share over the scenarios, and the events found, summed).

``familiar after`` is the trade-off, measured in the stream itself on the ``object``
scenario: for each event of the test phase (a box by the wall, passed again and again) that
raises an alarm (novelty above the benchmark's threshold, the 0.99 quantile of the learning
phase's calibration scores: no labels), the presentations from its first alarm until the
novelty first falls to the threshold, and the metres of route they span; the median over the
events and seeds. The learn-then-score protocol is not run: the delay is an option of a
stream, and a delayed detector's ``fit`` and ``score`` are the plain detector's.

Run: ``PYTHONPATH=src .venv/bin/python scripts/streaming_delay_benchmark.py`` (about 15 CPU
minutes); quoted in docs/streaming.md.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from habsom.evaluation.detectors import DETECTORS, delayed_detector, make_detector
from habsom.evaluation.metrics import threshold
from habsom.evaluation.runner import Config, Row, run_benchmark
from habsom.evaluation.scenarios import SCENARIOS, build_scenario

#: The detector studied (the ``detect`` preset's model and readout).
BASE = ("gwr", "range")
FORMS = ("rolling", "block", "hold", "defer")
DELAYS = (2, 5, 10, 20)
QUANTILE = 0.99  # the benchmark's alarm threshold


def register(forms: tuple[str, ...], delays: tuple[int, ...]) -> list[str]:
    """The plain detector and its delayed variants, registered with the benchmark."""
    names = ["-".join(BASE)]
    for form in forms:
        for delay in delays:
            spec = delayed_detector(*BASE, form, delay)
            DETECTORS.setdefault(spec.name, spec)
            names.append(spec.name)
    return names


def familiar(names: list[str], seeds: int) -> dict[str, tuple[float, float, int]]:
    """Per detector: the median presentations and metres from an event's first alarm until
    the novelty falls to the threshold, on ``object``, and the events counted."""
    runs: dict[str, list[tuple[int, float]]] = {n: [] for n in names}
    for seed in range(seeds):
        sc = build_scenario("object", seed)
        X, n = np.concatenate([sc.learn, sc.test]), len(sc.learn)
        step = sc.steps("test")
        for name in names:
            s = make_detector(name, seed, X.shape[1]).stream(X)
            thr = threshold(s[sc.calibration_start : n], QUANTILE)
            test = s[n:]
            for a, b in sc.events():
                above = np.flatnonzero(test[a:b] > thr)
                if not len(above):
                    continue  # no alarm: nothing to become familiar
                first = a + int(above[0])
                below = np.flatnonzero(test[first:] <= thr)
                k = int(below[0]) if len(below) else len(test) - first
                runs[name].append((k, float(step[first : first + k].sum())))
    return {
        name: (
            float(np.median([k for k, _ in r])) if r else float("nan"),
            float(np.median([m for _, m in r])) if r else float("nan"),
            len(r),
        )
        for name, r in runs.items()
    }


def _median(rows: list[Row], attr: str) -> float:
    xs = [getattr(r, attr) for r in rows if r.status == "ok" and getattr(r, attr) is not None]
    return float(np.median(xs)) if xs else float("nan")


def table(
    rows: list[Row],
    names: list[str],
    scenarios: list[str],
    fam: dict[str, tuple[float, float, int]],
) -> str:
    """The markdown table (see the module's text)."""
    head = ["detector", *scenarios, "median", "events found", "familiar after"]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for name in names:
        mine = [r for r in rows if r.detector == name]
        au = [_median([r for r in mine if r.scenario == s], "auroc") for s in scenarios]
        share = [
            _median([r for r in mine if r.scenario == s], "budget_detected") for s in scenarios
        ]
        found = sum(
            _median([r for r in mine if r.scenario == s], "budget_found") for s in scenarios
        )
        k, m, count = fam.get(name, (float("nan"), float("nan"), 0))
        cells = [name, *(f"{a:.3f}" for a in au), f"**{np.median(au):.3f}**"]
        cells += [f"{np.mean(share):.0%} ({found:g})", f"{k:g} scans, {m:.2f} m ({count})"]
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
    names = register(forms, tuple(int(d) for d in args.delays.split(",")))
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
        fam = familiar(names, args.seeds) if "object" in scenarios else {}
    print()
    print(table(result.benchmark.rows, names, scenarios, fam))
    print(f"\n{time.process_time() - t0:.0f} CPU s")


if __name__ == "__main__":
    main()
