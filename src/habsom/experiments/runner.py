"""``habsom reproduce``: every experiment over many seeds, spread over the cores, then the
claims, figures, ``summary.json`` and ``REPORT.md``.

All configurations (the paper's filter, the candidate variants, the ablations) are run on
every seed: the simulated passes are shared, so the extra configurations cost little.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from habsom.core.params import Interval, Param, Table
from habsom.experiments import evidence as ev
from habsom.experiments.claims import ClaimResult, evaluate
from habsom.experiments.errors import ExperimentError
from habsom.experiments.model_evidence import model_section
from habsom.experiments.protocol import SeedResult, run_seed
from habsom.experiments.report import summary, write_report, write_summary
from habsom.experiments.trials import ScanPassSource, sim_source
from habsom.experiments.variants import (
    ABLATIONS,
    COMBINATIONS,
    CORRIDOR_ABLATIONS,
    DEFAULT_VARIANT,
    MODEL_VARIANTS,
    VARIANTS,
    Variant,
    get,
)
from habsom.models.registry import takes
from habsom.viz.experiments import Column, plot_evidence, plot_experiment, plot_recovery

__all__ = [
    "MAX_SEEDS",
    "REPRODUCE_PARAMS",
    "Reproduction",
    "check_options",
    "reproduce",
    "run_seeds",
]

#: Most seeds of one reproduction (each runs every configuration's trials).
MAX_SEEDS = 10_000
#: The numbers :func:`reproduce` takes and the values each accepts (``None``: the default).
REPRODUCE_PARAMS: Table = (
    Param("seeds", "seeds 0 .. seeds-1", (Interval(int, 1, MAX_SEEDS),)),
    Param("workers", "processes (default: one per core)", (Interval(int, 1, None), None)),
)


def check_options(**values: object) -> None:
    """Each of ``values`` checked against its parameter of :data:`REPRODUCE_PARAMS` (by
    name): :class:`~habsom.experiments.errors.ExperimentError` names the first one refused.

    >>> check_options(seeds=0)
    Traceback (most recent call last):
    ...
    habsom.experiments.errors.ExperimentError: seeds=0 must lie in [1, 10000]
    """
    for p in REPRODUCE_PARAMS:
        if p.name in values and not p.ok(values[p.name]):
            raise ExperimentError(p.message(values[p.name]))


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` measured and wrote."""

    variant: str
    seeds: int
    elapsed_s: float
    claims: dict[str, list[ClaimResult]]
    files: list[Path]


def _job(
    seed: int, source: ScanPassSource, names: Sequence[str], n_learning: int
) -> list[SeedResult]:
    return run_seed(seed, source, [get(n) for n in names], n_learning=n_learning)


def run_seeds(
    seeds: Sequence[int],
    source: ScanPassSource,
    variants: Sequence[Variant],
    *,
    workers: int = 1,
    n_learning: int = 3,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, list[SeedResult]]:
    """Run :func:`~habsom.experiments.protocol.run_seed` for every seed, ``workers`` processes.

    ``progress(done, total)`` is called as seeds finish. Returns the results per variant
    name, seeds in order (identical for any ``workers``).
    """
    names = [v.name for v in variants]
    job = partial(_job, source=source, names=names, n_learning=n_learning)
    per_seed: list[list[SeedResult]] = []

    def collect(results: Iterable[list[SeedResult]]) -> None:
        for rs in results:
            per_seed.append(rs)
            if progress is not None:
                progress(len(per_seed), len(seeds))

    if workers <= 1 or len(seeds) <= 1:
        collect(job(s) for s in seeds)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(seeds))) as pool:
            collect(pool.map(job, seeds))
    return {n: [rs[i] for rs in per_seed] for i, n in enumerate(names)}


def _exp1_columns(rs: Sequence[SeedResult]) -> list[Column]:
    def over(exp: str, name: str) -> list:  # type: ignore[type-arg]
        return [r.trial(exp, name) for r in rs]

    a = [(t.name, over("exp1", t.name)) for t in rs[0].experiments["exp1"] if t.env == "A"]
    c_last = [t.name for t in rs[0].experiments["control"] if t.learn][-1]
    b = [
        ("B after A", over("exp1", "B")),
        (f"{c_last} (last control training)", over("control", c_last)),
        ("B after control", over("control", "B")),
    ]
    return [("Corridor A: learning (L) and non-learning (N) trials", a), ("Corridor B", b)]


def _exp2_columns(rs: Sequence[SeedResult], reading: str) -> list[Column]:
    cols: list[Column] = []
    for task, head in (
        ("exp2a", "(a) learning in A* (door open), non-learning in A"),
        ("exp2b", "(b) learning in B, non-learning in A"),
    ):
        key = f"{task}/{reading}"
        cols.append(
            (head, [(t.name, [r.trial(key, t.name) for r in rs]) for t in rs[0].experiments[key]])
        )
    return cols


_READING_TITLE = {
    "weights": "weights learned in A, efficacies back at y0",
    "state": "whole state learned in A",
}


def _figures(out: Path, name: str, title: str, rs: Sequence[SeedResult]) -> list[Path]:
    files = [out / f"{name}_exp1.png"]
    plot_experiment(
        files[0],
        _exp1_columns(rs),
        title=f"Experiment 1 ({title}; forgetting off), {len(rs)} seeds",
    )
    for reading in ("weights", "state"):
        f = out / f"{name}_exp2_{reading}.png"
        plot_experiment(
            f,
            _exp2_columns(rs, reading),
            title=f"Experiment 2 ({title}; forgetting on), from the {_READING_TITLE[reading]}, "
            f"{len(rs)} seeds",
        )
        files.append(f)
    return files


def _median(values: Sequence[float]) -> float:
    """Median of the finite-or-infinite values, NaN when there are none (no warning)."""
    a = np.asarray(values, dtype=float)
    a = a[~np.isnan(a)]
    return float(np.median(a)) if a.size else float("nan")


def reproduce(
    *,
    seeds: int = 20,
    out: str | os.PathLike[str] = "results",
    variant: str = "paper",
    workers: int | None = None,
    source: ScanPassSource = sim_source,
    n_learning: int = 3,
    figures: bool = True,
    command: str = "habsom reproduce",
    progress: Callable[[int, int], None] | None = None,
) -> Reproduction:
    """Run the paper's experiments over ``seeds`` seeds and write the results into ``out``.

    Parameters
    ----------
    seeds : int, default=20
        Seeds ``0 .. seeds-1`` (initial weights, start offsets, sensor noise).
    out : path, default="results"
        Folder for ``summary.json``, ``REPORT.md``, ``comparison.json`` and the figures.
    variant : str, default="paper"
        The configuration ``summary.json`` and the claims table describe.
    workers : int, optional
        Processes; the machine's core count when omitted.
    source : ScanPassSource, default=habsom's simulator
        Where passes come from.
    n_learning : int, default=3
        Learning trials per experiment.
    figures : bool, default=True
        Draw the figures.
    command : str
        The command line quoted in the report.
    progress : callable, optional
        ``progress(done, total)`` as seeds finish (the CLI draws a progress bar with it).
    """
    t0 = time.perf_counter()
    check_options(seeds=seeds, workers=workers)
    main = get(variant)
    configs = _configurations(main)
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    results = run_seeds(
        list(range(seeds)),
        source,
        list(configs.values()),
        workers=n_workers,
        n_learning=n_learning,
        progress=progress,
    )
    claims = {n: evaluate(rs) for n, rs in results.items()}
    # The corridors as shipped (and the main configuration, whatever it is).
    tables = [n for n in configs if n not in CORRIDOR_ABLATIONS or n == main.name]
    # The evidence of the SOM's findings is measured on a map's grid: models with a map size.
    grid = [n for n in tables if takes(configs[n].model, "rows")]
    per_seed_ev = {n: [ev.measure(r) for r in results[n]] for n in grid}
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    if figures:
        files += _draw(outdir, main, configs, results, per_seed_ev)
    elapsed = time.perf_counter() - t0
    write_summary(outdir / "summary.json", summary(main.name, seeds, elapsed, claims[main.name]))
    write_summary(
        outdir / "comparison.json",
        {
            "seeds": seeds,
            "configurations": [summary(n, seeds, elapsed, c) for n, c in claims.items()],
        },
    )
    ev_median = {n: {k: _median([q[k] for q in per_seed_ev[n]]) for k in ev.EVIDENCE} for n in grid}
    write_report(
        outdir / "REPORT.md",
        command=command,
        main=main,
        seeds=seeds,
        elapsed_s=elapsed,
        results={n: claims[n] for n in tables if n not in COMBINATIONS or n == main.name},
        combinations={n: c for n, c in claims.items() if n in COMBINATIONS or n in VARIANTS},
        configs=configs,
        evidence={n: ev_median[n] for n in grid if n not in COMBINATIONS},
        evidence_meaning=ev.EVIDENCE,
        figures=[f.name for f in files],
        rehearsal_test=(
            [("paper", "unique-door"), (DEFAULT_VARIANT, f"{DEFAULT_VARIANT}+unique-door")],
            claims,
            _rehearsal(results),
        ),
        extra=[
            model_section(
                ["paper", DEFAULT_VARIANT, m],
                results,
                claims,
                {n: configs[n].title for n in configs},
                m,
            )
            for m in MODEL_VARIANTS
        ],
    )
    files += [outdir / "summary.json", outdir / "comparison.json", outdir / "REPORT.md"]
    return Reproduction(main.name, seeds, elapsed, claims, files)


def _configurations(main: Variant) -> dict[str, Variant]:
    """The main configuration first, then every variant, ablation and model variant once."""
    configs = {main.name: main}
    for v in (
        *VARIANTS.values(),
        *ABLATIONS.values(),
        *COMBINATIONS.values(),
        *CORRIDOR_ABLATIONS.values(),
        *MODEL_VARIANTS.values(),
    ):
        configs.setdefault(v.name, v)
    return configs


def _rehearsal(results: dict[str, list[SeedResult]]) -> dict[str, dict[str, float]]:
    """Median share of the closed door's winners shared with other doors, per configuration."""
    return {
        n: {
            f"reach{k}": _median([ev.closed_door_shared(r, reach=k) for r in results[n]])
            for k in (0, 1)
        }
        for n in ("paper", DEFAULT_VARIANT, *CORRIDOR_ABLATIONS)
    }


def _draw(
    outdir: Path,
    main: Variant,
    configs: dict[str, Variant],
    results: dict[str, list[SeedResult]],
    per_seed_ev: dict[str, list[dict[str, float]]],
) -> list[Path]:
    """The habituation curves, the main and reference configurations' figures, the evidence."""
    from habsom.viz.figures import plot_habituation_curves

    files = [outdir / "fig1_habituation.png", outdir / "fig1_recovery.png"]
    plot_habituation_curves(files[0])
    plot_recovery(files[1])
    for n in [main.name] + [n for n in ("paper", DEFAULT_VARIANT) if n != main.name]:
        files += _figures(outdir, n, configs[n].title, results[n])
    f = outdir / "evidence.png"
    plot_evidence(f, {n: q for n, q in per_seed_ev.items() if n not in COMBINATIONS})
    files.append(f)
    return files
