"""Habituation over the four laps of the UCI wall-following robot (``habsom uci``).

Four clockwise laps of one room; the laps are not marked in the data, so they are taken as
four equal quarters of the log. Four conditions, each over many seeds:

1. ``learn``: learning, forgetting off; novelty should fall from lap 1 to lap 2 and stay low;
2. ``test``: a non-learning pass over the whole log after the four laps;
3. ``forget``: learning with forgetting on at the filter's default ``tau_recover``
   (presentations), which at the log's rate may be far shorter than a lap;
4. ``forget_s``: learning with forgetting on, the time constant stated in a time base of
   the user's choice, seconds by default (see :mod:`habsom.timebase`).

Every number the study writes (scans, sensors, rate, the time constants) is computed from
the log and the arguments, not assumed.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.params import Interval, Param, Table, check_value
from habsom.models.som import FilterParams, NoveltyFilter
from habsom.timebase import TimeBase, to_presentations

__all__ = [
    "CONDITIONS",
    "MAX_SEEDS",
    "STUDY_PARAMS",
    "UciStudy",
    "check_study",
    "lap_means",
    "run_conditions",
    "run_study",
]

#: The conditions, in the order they are reported.
CONDITIONS = ("learn", "test", "forget", "forget_s")

#: Most seeds of one study (each runs the four conditions over the whole log).
MAX_SEEDS = 10_000
_POSITIVE = (Interval(float, 0, None, "neither"),)
#: The study's numbers and the values each accepts (finite, in range); the time constant
#: must also be at least the filter's ``alpha`` once in presentations (the filter says so).
STUDY_PARAMS: Table = (
    Param("seeds", "filters (seeds) per condition", (Interval(int, 1, MAX_SEEDS),)),
    Param("max_range_m", "sonar threshold (m)", _POSITIVE),
    Param("tau_recover", "forgetting time constant of condition 4, in time_base units", _POSITIVE),
)


def check_study(**values: Any) -> None:
    """Each of ``values`` checked against its parameter of :data:`STUDY_PARAMS` (by name):
    :class:`~habsom.errors.ParameterError` names the first one refused.

    >>> check_study(seeds=0)
    Traceback (most recent call last):
    ...
    habsom.errors.ParameterError: seeds=0 must lie in [1, 10000]
    """
    for p in STUDY_PARAMS:
        if p.name in values:
            check_value(p, values[p.name])


def lap_means(novelty: NDArray[np.float64], laps: int = 4) -> NDArray[np.float64]:
    """Mean novelty of each of ``laps`` equal parts of the last axis, for each row (seed)."""
    parts = np.array_split(np.arange(novelty.shape[-1]), laps)
    return np.stack([novelty[..., p].mean(axis=-1) for p in parts], axis=-1)


def run_conditions(
    X: NDArray[np.float64],
    seeds: int,
    *,
    rate: float,
    tau_recover: float,
    time_base: TimeBase = "second",
) -> dict[str, NDArray[np.float64]]:
    """Novelty of every scan, shape ``(seeds, n)``, under each of :data:`CONDITIONS`.

    ``tau_recover`` (in ``time_base`` units, converted at ``rate`` scans per second) is the
    forgetting time constant of condition ``forget_s``.
    """
    from habsom.core.memory import check_memory

    check_study(seeds=seeds, tau_recover=tau_recover)
    n_bytes = len(CONDITIONS) * seeds * len(X) * 8
    check_memory(f"the novelty of seeds={seeds} over {len(X)} scans in 4 conditions", n_bytes)
    tau_s = to_presentations(tau_recover, time_base, rate=rate)
    out = {k: np.empty((seeds, len(X))) for k in CONDITIONS}
    for s in range(seeds):
        f = NoveltyFilter(X.shape[1], seed=s)
        out["learn"][s] = f.process(X, forget=False)
        out["test"][s] = f.process(X, learn=False)
        out["forget"][s] = NoveltyFilter(X.shape[1], seed=s).process(X, forget=True)
        g = NoveltyFilter(X.shape[1], seed=s, tau_recover=tau_s)
        out["forget_s"][s] = g.process(X, forget=True)
    return out


@dataclass(frozen=True)
class UciStudy:
    """The study's measured numbers and what was run; :meth:`table` and :meth:`to_json`."""

    source: str
    scans: int
    sensors: int
    rate_hz: float
    seeds: int
    max_range_m: float
    tau_recover: float
    time_base: TimeBase
    command: str
    runs: dict[str, NDArray[np.float64]] = field(repr=False)

    @property
    def default_tau_recover(self) -> float:
        """The filter's default forgetting time constant (presentations)."""
        return float(FilterParams().tau_recover)

    @property
    def labels(self) -> dict[str, str]:
        """A one-line description of each condition, with its computed time constants."""
        tau_d = self.default_tau_recover
        tau_p = to_presentations(self.tau_recover, self.time_base, rate=self.rate_hz)
        unit = {"second": "s", "presentation": "presentations", "metre": "m"}[self.time_base]
        return {
            "learn": "1. learning, forgetting off",
            "test": "2. non-learning pass after the four laps",
            "forget": f"3. forgetting on, tau_recover = {tau_d:g} presentations "
            f"({tau_d / self.rate_hz:.3g} s at {self.rate_hz:g} Hz)",
            "forget_s": f"4. forgetting on, tau_recover = {self.tau_recover:g} {unit} "
            f"({tau_p:,.0f} presentations, {tau_p / self.rate_hz:,.4g} s at {self.rate_hz:g} Hz)",
        }

    @property
    def per_seed(self) -> dict[str, NDArray[np.float64]]:
        """Lap means, shape ``(seeds, 4)``, of each condition."""
        return {k: lap_means(v) for k, v in self.runs.items()}

    @property
    def ratio(self) -> NDArray[np.float64]:
        """Lap 1 over lap 2, forgetting off, per seed."""
        m = self.per_seed["learn"]
        return np.asarray(m[:, 0] / m[:, 1])

    @property
    def lap4_le_lap2(self) -> int:
        """Seeds on which lap 4 is no more novel than lap 2 (forgetting off)."""
        m = self.per_seed["learn"]
        return int((m[:, 3] <= m[:, 1]).sum())

    def summary(self) -> str:
        """One line: the lap-1/lap-2 ratio and the lap-4 check, over the seeds."""
        r = self.ratio
        return (
            f"lap 1 / lap 2 (forgetting off): min {r.min():.2f}, mean {r.mean():.2f}; "
            f"{int((r >= 1.5).sum())}/{self.seeds} seeds >= 1.5; lap 4 <= lap 2 in "
            f"{self.lap4_le_lap2}/{self.seeds} seeds"
        )

    def rows(self) -> list[str]:
        """The Markdown table, one string per line (never wrapped)."""
        rows = ["| condition | lap 1 | lap 2 | lap 3 | lap 4 |", "|---|---|---|---|---|"]
        for k, name in self.labels.items():
            m, sd = self.per_seed[k].mean(0), self.per_seed[k].std(0)
            cells = " | ".join(f"{a:.3f} ± {b:.3f}" for a, b in zip(m, sd, strict=True))
            rows.append(f"| {name} | {cells} |")
        return rows

    def table(self) -> str:
        """The whole ``table.md``: what was run, the table, the summary, the command."""
        return (
            f"Mean novelty per lap (± s.d. over {self.seeds} seeds) on `{self.source}`: "
            f"{self.scans} scans, {self.sensors} sensors, {self.rate_hz:g} Hz. Laps are not "
            "marked in the data: four equal quarters.\n\n"
            + "\n".join(self.rows())
            + f"\n\n{self.summary()}\n\nCommand: `{self.command}`\n"
        )

    def to_json(self) -> dict[str, Any]:
        """Everything measured, for ``results.json``."""
        r = self.ratio
        return {
            "command": self.command,
            "data": self.source,
            "scans": self.scans,
            "sensors": self.sensors,
            "seeds": self.seeds,
            "laps": "not marked in the data: four equal quarters of the log",
            "max_range_m": self.max_range_m,
            "rate_hz": self.rate_hz,
            "tau_recover": self.tau_recover,
            "time_base": self.time_base,
            "conditions": self.labels,
            "lap_means": {k: v.mean(0).round(4).tolist() for k, v in self.per_seed.items()},
            "lap_means_sd_over_seeds": {
                k: v.std(0).round(4).tolist() for k, v in self.per_seed.items()
            },
            "lap1_over_lap2": {
                "min": round(float(r.min()), 3),
                "mean": round(float(r.mean()), 3),
                "seeds_at_least_1.5": int((r >= 1.5).sum()),
            },
            "seeds_lap4_le_lap2": self.lap4_le_lap2,
        }


def run_study(
    X: NDArray[np.float64],
    *,
    rate_hz: float,
    seeds: int,
    tau_recover: float,
    time_base: TimeBase = "second",
    max_range_m: float,
    source: str,
    command: str,
) -> UciStudy:
    """Run the four conditions on the inputs ``X`` (scans at ``rate_hz``) over ``seeds``."""
    runs = run_conditions(X, seeds, rate=rate_hz, tau_recover=tau_recover, time_base=time_base)
    return UciStudy(
        source=source,
        scans=len(X),
        sensors=X.shape[1],
        rate_hz=rate_hz,
        seeds=seeds,
        max_range_m=max_range_m,
        tau_recover=tau_recover,
        time_base=time_base,
        command=command,
        runs=runs,
    )


#: What :func:`study_files` writes into its folder.
OUTPUT_NAMES = ("novelty.png", "table.md", "results.json")


def study_files(
    source: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    seeds: int,
    tau_recover: float,
    time_base: TimeBase,
    max_range_m: float,
    described_as: str,
    command: str,
) -> tuple[UciStudy, list[Path]]:
    """Read a UCI log, run the study, write its figure, table and JSON into ``out_dir``.

    The numbers are checked first (:data:`STUDY_PARAMS`), every output (not an input, not a
    folder) before the log is read, and each is written atomically. Returns the study and the files written.
    """
    from habsom._atomic import atomic_path, check_outputs
    from habsom.io import read_log
    from habsom.io.prepare import to_inputs
    from habsom.io.uci import RATE_HZ
    from habsom.viz.figures import plot_lap_novelty

    check_study(seeds=seeds, tau_recover=tau_recover, max_range_m=max_range_m)
    folder = Path(out_dir)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"out_dir {folder}: a file, not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    files = [folder / n for n in OUTPUT_NAMES]
    check_outputs(files, inputs=[source])
    X = to_inputs(read_log(source, "uci"), max_range=max_range_m)
    study = run_study(
        X,
        rate_hz=RATE_HZ,  # the data set's documented rate: the file records no time
        seeds=seeds,
        tau_recover=tau_recover,
        time_base=time_base,
        max_range_m=max_range_m,
        source=described_as,
        command=command,
    )
    plot_lap_novelty(
        files[0],
        study.runs,
        study.labels,
        rate_hz=RATE_HZ,
        title=f"habsom on the UCI wall-following robot: {study.sensors} real sonars, four laps",
    )
    with atomic_path(files[1]) as tmp:
        tmp.write_text(study.table(), encoding="utf-8")
    with atomic_path(files[2]) as tmp:
        tmp.write_text(json.dumps(study.to_json(), indent=2) + "\n", encoding="utf-8")
    return study, files
