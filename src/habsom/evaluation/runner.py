"""Run detectors on scenarios under both protocols and collect one row per run.

Protocols (:data:`PROTOCOLS`):

``learn-then-score``
    ``fit`` the learning phase, then ``score`` the test phase with the model frozen.
``streaming``
    ``stream`` the learning phase and then the test phase: each scan scored, then learned.

A place-aware detector (its class sets ``uses_place = True``,
:class:`~habsom.evaluation.detectors.PlaceDetector`) is called ``fit(X, place=...)``,
``score(X, place=...)`` and ``stream(X, place=...)`` with the place keys of the same scans
(:meth:`Scenario.places <habsom.evaluation.scenarios.Scenario.places>`; ``None`` where the
scenario has no odometry): :func:`call`. Every other detector is called with the scans alone,
as it always was. A scenario whose scans are another's (a drift scenario and its base,
:data:`~habsom.evaluation.scenarios.SAME_SCANS`) runs only its place-aware detectors when
the other runs too: every other detector's rows are copies of its rows there (the same
scans, scores and measures; ``reason`` says so).

Two alarm thresholds per run, both set without labels from scores of plain scans, the
learning phase's last run (its last pass or lap; its last third when it is one run,
:attr:`Scenario.calibration_start`): in the streaming protocol the scores the stream gave
them; in learn-then-score the scores of a second copy of the detector fitted on the runs
before (a model's scores on its own training scans would be biased low). The first is the
``quantile`` (0.99) of those scores; the second, for the event headline, the lowest
threshold at which they give at most one alarm per 10 m of route (simulator) or per 100
scans (real data, no odometry): :func:`~habsom.evaluation.metrics.budget_threshold`.
Each row also holds the AUROC against the scenario's echo labels, where it has them.

Timing and memory are measured side by side in the same run: every detector of a scenario
and seed runs in the same process one after the other, on one thread (BLAS and OpenMP
pools limited by ``threadpoolctl``). Times are CPU seconds of the process
(``time.process_time``), so a machine shared with other work skews them far less than wall
time. Throughput is scans per CPU second of ``score`` (learn-then-score) or of ``stream``
(of the scans the detector was given: a thinned detector, :class:`Thinned`, is given every
``k``-th). Peak memory is ``tracemalloc``'s peak during a second, untimed run on the first
seed of the largest scenario (UCI when it runs), on the first :data:`MEMORY_SCANS` (1,000
learning and 300 test scans: tracemalloc slows Python code several-fold); Python and NumPy
allocations, memory that compiled libraries allocate on their own is not seen.

A detector whose library is missing, or whose probe (streaming the first 50 scans, after a
warm-up that compiles and imports) says the run would take longer than ``budget_s``, gives
a row with ``status="skipped"`` and the reason. Peak memory is measured only where the run
is predicted to take under a third of the budget (``None`` otherwise).
"""

from __future__ import annotations

import math
import os
import platform
import time
import tracemalloc
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import msgspec
import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from habsom.core.params import Interval, Param, Table
from habsom.evaluation.detectors import (
    DETECTORS,
    BatchDetector,
    Detector,
    Thinned,
    make_detector,
    stride,
)
from habsom.evaluation.errors import (
    DetectorUnavailableError,
    EvaluationError,
    ScenarioUnavailableError,
)
from habsom.evaluation.explain import median_facts, scenario_facts
from habsom.evaluation.metrics import BUDGET, alarm_stats, auprc, auroc, budget_threshold, threshold
from habsom.evaluation.scenarios import SAME_SCANS, SCENARIOS, Scenario, build_scenario

__all__ = [
    "CONFIG_PARAMS",
    "MAX_SEEDS",
    "PROTOCOLS",
    "SCHEMA_VERSION",
    "Benchmark",
    "Config",
    "Result",
    "Row",
    "Trace",
    "call",
    "encode_benchmark",
    "read_benchmark",
    "run_benchmark",
    "run_task",
    "uses_place",
]

PROTOCOLS = ("learn-then-score", "streaming")
Places = NDArray[np.float64] | None
SCHEMA_VERSION = 2
_PROBE = 50
#: Learning and test scans of the (untimed) peak-memory runs: full benchmark, ``--quick``.
MEMORY_SCANS = {False: (1000, 300), True: (200, 100)}


class Row(msgspec.Struct, kw_only=True):
    """One run: a detector on one scenario, one protocol, one seed (``benchmark.json``)."""

    detector: str
    family: str
    scenario: str
    protocol: str
    seed: int
    status: str  # "ok" or "skipped"
    reason: str = ""
    stream_mode: str = ""
    stride: int = 1  # the detector saw every stride-th scan (DetectorSpec.max_scans)
    n_learn: int = 0
    n_test: int = 0
    n_novel: int = 0
    n_events: int = 0
    auroc: float | None = None
    auprc: float | None = None
    threshold: float | None = None
    detected: float | None = None
    median_delay_scans: float | None = None
    false_alarms: int | None = None
    false_alarm_rate: float | None = None
    false_alarms_per_10m: float | None = None
    # against the echo labels (simulator scenarios)
    auroc_echo: float | None = None
    # the event headline: alarms at the false-alarm budget's threshold (BUDGET)
    budget_threshold: float | None = None
    budget_found: int | None = None
    budget_detected: float | None = None
    budget_delay_scans: float | None = None
    budget_false_alarms: int | None = None
    budget_false_alarms_per: float | None = None  # per 10 m (simulator) or 100 scans
    fit_s: float | None = None
    run_s: float | None = None
    throughput_scans_s: float | None = None
    peak_memory_kib: float | None = None
    total_s: float | None = None  # everything this row cost: probe, calibration, memory run


class Benchmark(msgspec.Struct, kw_only=True):
    """The whole of ``benchmark.json``."""

    schema_version: int
    command: str
    habsom_version: str
    machine: dict[str, str]
    seeds: int
    quick: bool
    quantile: float
    budget_s: float
    detectors: list[str]
    scenarios: list[str]
    protocols: list[str]
    elapsed_s: float
    cpu_s: float  # CPU seconds of every task, summed over processes
    rows: list[Row]
    scenario_notes: dict[str, str] = msgspec.field(default_factory=dict)
    # What each scenario's scans look like (habsom.evaluation.explain), medians over seeds.
    scenario_facts: dict[str, dict[str, float]] = msgspec.field(default_factory=dict)


#: Most seeds of one benchmark run.
MAX_SEEDS = 10_000
#: The numbers of :class:`Config` and the values each accepts (finite, in range).
CONFIG_PARAMS: Table = (
    Param("seeds", "seeds 0 .. seeds-1", (Interval(int, 1, MAX_SEEDS),)),
    Param(
        "quantile",
        "of learning-phase scores: the alarm threshold",
        (Interval(float, 0, 1, "neither"),),
    ),
    Param(
        "budget_s",
        "longest predicted run attempted (CPU s)",
        (Interval(float, 0, None, "neither"),),
    ),
)


@dataclass(frozen=True)
class Trace:
    """The scores of one run, kept for the figures (first seed only)."""

    detector: str
    scenario: str
    protocol: str
    scores: NDArray[np.float64]
    threshold: float


@dataclass(frozen=True)
class Config:
    """What to run.

    Attributes
    ----------
    seeds : int
        Seeds ``0 .. seeds-1``: each gives its own scenario data and detector seeds.
    quick : bool
        Smaller scenarios (a smoke test).
    detectors, scenarios : tuple of str
        Names from :data:`~habsom.evaluation.detectors.DETECTORS` and
        :data:`~habsom.evaluation.scenarios.SCENARIOS`.
    protocols : tuple of str
    quantile : float
        Of learning-phase scores: the alarm threshold.
    budget_s : float
        Longest predicted run (one detector, scenario, protocol, seed; CPU seconds) that is
        attempted: finite, above 0 (:data:`CONFIG_PARAMS` holds every number's range).
    memory : bool
        Measure peak memory (one untimed extra run per detector, scenario and protocol).
    data : str, optional
        Folder with the real data sets (see :func:`~habsom.evaluation.scenarios.data_dir`).
    """

    seeds: int = 3
    quick: bool = False
    detectors: tuple[str, ...] = tuple(DETECTORS)
    scenarios: tuple[str, ...] = tuple(SCENARIOS)
    protocols: tuple[str, ...] = PROTOCOLS
    quantile: float = 0.99
    budget_s: float = 20.0
    memory: bool = True
    data: str | None = None

    def __post_init__(self) -> None:
        for p in CONFIG_PARAMS:
            value = getattr(self, p.name)
            if not p.ok(value):
                raise EvaluationError(p.message(value))
        for kind, names, known in (
            ("detector", self.detectors, DETECTORS),
            ("scenario", self.scenarios, SCENARIOS),
            ("protocol", self.protocols, PROTOCOLS),
        ):
            bad = [n for n in names if n not in known]
            if bad:
                raise EvaluationError(f"unknown {kind} {bad[0]!r}; known: {', '.join(known)}")
            if not names:
                raise EvaluationError(f"no {kind} to run")


@dataclass
class Result:
    """What :func:`run_benchmark` returns: the JSON document and the first seed's traces."""

    benchmark: Benchmark
    traces: list[Trace] = field(default_factory=list)
    scenarios: dict[str, Scenario] = field(default_factory=dict)


# ---------------------------------------------------------------------------- one run


def _stream_mode(det: Detector) -> str:
    if isinstance(det, Thinned):
        return f"{_stream_mode(det.inner)}, every {_nth(det.k)} scan (the rest hold the last score)"
    if isinstance(det, BatchDetector):
        if type(det).stream is not BatchDetector.stream:
            return "exact: every earlier scan"
        r = det.refit
        return f"refit: blocks of max({r.block}, n/10) scans, last {r.window} scans"
    return "online"


def _nth(k: int) -> str:
    """``k`` as an ordinal.

    >>> [_nth(k) for k in (2, 3, 4, 11, 12, 13, 21, 22, 23, 37)]
    ['2nd', '3rd', '4th', '11th', '12th', '13th', '21st', '22nd', '23rd', '37th']
    """
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _clock() -> float:
    """CPU seconds of this process, all threads: a busy machine slows it far less than wall."""
    return time.process_time()


def uses_place(det: Detector) -> bool:
    """Whether ``det`` (or the detector a :class:`Thinned` wraps) takes place keys: its class
    sets ``uses_place = True``."""
    inner = det.inner if isinstance(det, Thinned) else det
    return bool(getattr(type(inner), "uses_place", False))


def call(
    det: Detector, method: str, X: NDArray[np.float64], place: NDArray[np.float64] | None
) -> Any:
    """``det.fit``, ``score`` or ``stream`` (``method``) of ``X``: with ``place=place`` (each
    row's place key, or ``None``) for a place-aware detector (:func:`uses_place`), as ever
    for any other. A thinned place-aware detector gets every ``k``-th row and key
    (:class:`Thinned` thins both)."""
    if not uses_place(det):
        return getattr(det, method)(X)
    return getattr(det, method)(X, place=place)


def _places(sc: Scenario, phase: str, a: int = 0, b: int | None = None) -> Places:
    """The place keys of scans ``[a, b)`` of ``phase`` (``None``: the scenario has none)."""
    p = sc.places(phase)
    return None if p is None else p[a:b]


def _streamed(sc: Scenario) -> Places:
    """The place keys of the learning phase then the test phase (a streaming run)."""
    lp, tp = sc.places("learn"), sc.places("test")
    return None if lp is None or tp is None else np.concatenate([lp, tp])


def _learn_then_score(
    det: Detector, build: Callable[[], Detector], sc: Scenario
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """Scores of the test phase, calibration scores, fit and score seconds."""
    cut = sc.calibration_start
    cal = build()
    call(cal, "fit", sc.learn[:cut], _places(sc, "learn", 0, cut))
    calibration = call(cal, "score", sc.learn[cut:], _places(sc, "learn", cut))
    t0 = _clock()
    call(det, "fit", sc.learn, sc.places("learn"))
    t1 = _clock()
    scores = call(det, "score", sc.test, sc.places("test"))
    t2 = _clock()
    return scores, calibration, t1 - t0, t2 - t1


def _streaming(
    det: Detector, sc: Scenario
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    n = len(sc.learn)
    X = np.concatenate([sc.learn, sc.test])
    place = _streamed(sc)
    t0 = _clock()
    s = call(det, "stream", X, place)
    t1 = _clock()
    return s[n:], s[sc.calibration_start : n], 0.0, t1 - t0


def _probe(build: Callable[[], Detector], sc: Scenario) -> float:
    """Seconds per scan of a detector, streaming the first scans of the learning phase.

    A first, short stream warms up imports and compilation; the second is timed.
    """
    call(build(), "stream", sc.learn[:10], _places(sc, "learn", 0, 10))
    X = sc.learn[:_PROBE]
    place = _places(sc, "learn", 0, _PROBE)
    t0 = time.process_time()
    call(build(), "stream", X, place)
    return (time.process_time() - t0) / len(X)


def _predicted(per_scan: float, sc: Scenario, protocol: str) -> float:
    n = len(sc.learn) + len(sc.test)
    return per_scan * (n * 5 / 3 if protocol == "learn-then-score" else n)


def _peak_kib(
    build: Callable[[], Detector], sc: Scenario, protocol: str, scans: tuple[int, int]
) -> float:
    """``tracemalloc``'s peak (KiB) of a run on the first ``scans`` of each phase."""
    learn, test = sc.learn[: scans[0]], sc.test[: scans[1]]
    lp, tp = _places(sc, "learn", 0, scans[0]), _places(sc, "test", 0, scans[1])
    tracemalloc.start()
    try:
        det = build()
        if protocol == "learn-then-score":
            call(det, "fit", learn, lp)
            call(det, "score", test, tp)
        else:
            both = None if lp is None or tp is None else np.concatenate([lp, tp])
            call(det, "stream", np.concatenate([learn, test]), both)
        return tracemalloc.get_traced_memory()[1] / 1024
    finally:
        tracemalloc.stop()


def _build(name: str, seed: int, dim: int, k: int) -> Detector:
    det = make_detector(name, seed, dim)
    return Thinned(det, k) if k > 1 else det


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _one(
    name: str,
    sc: Scenario,
    protocol: str,
    seed: int,
    cfg: Config,
    per_scan: dict[str, float],
) -> tuple[Row, Trace | None]:
    spec = DETECTORS[name]
    k = stride(spec.cap(cfg.quick), len(sc.learn) + len(sc.test))
    base = Row(
        detector=name,
        family=spec.family,
        scenario=sc.name,
        protocol=protocol,
        seed=seed,
        status="ok",
        stride=k,
        n_learn=len(sc.learn),
        n_test=len(sc.test),
        n_novel=int(sc.labels.sum()),
        n_events=len(sc.events()),
    )
    replace = msgspec.structs.replace
    dim = sc.learn.shape[1]
    build = partial(_build, name, seed, dim, k)
    try:
        det = build()
    except DetectorUnavailableError as exc:
        return replace(base, status="skipped", reason=str(exc)), None
    if name not in per_scan:
        per_scan[name] = _probe(build, sc)
    predicted = _predicted(per_scan[name], sc, protocol)
    if predicted > cfg.budget_s:
        return replace(
            base,
            status="skipped",
            stream_mode=_stream_mode(det),
            reason=f"too slow for the time budget: this run would take about {predicted:.0f} "
            f"CPU s (from a {_PROBE}-scan probe), over the budget of {cfg.budget_s:g} s",
        ), None
    # Throughput counts the scans the detector was given (a thinned one, every k-th).
    if protocol == "learn-then-score":
        scores, calibration, fit_s, run_s = _learn_then_score(det, build, sc)
        given = -(-len(sc.test) // k)
    else:
        scores, calibration, fit_s, run_s = _streaming(det, sc)
        given = -(-(len(sc.learn) + len(sc.test)) // k)
    rate = given / run_s if run_s > 0 else math.inf
    thr = threshold(calibration, cfg.quantile)
    row = replace(
        base,
        stream_mode=_stream_mode(det),
        fit_s=fit_s if protocol == "learn-then-score" else None,
        run_s=run_s,
        throughput_scans_s=_finite(rate),
        **_measures(sc, scores, calibration, thr),
    )
    return row, Trace(name, sc.name, protocol, np.asarray(scores, dtype=np.float64), thr)


def _measures(
    sc: Scenario, scores: NDArray[np.float64], calibration: NDArray[np.float64], thr: float
) -> dict[str, float | int | None]:
    """A run's ranking and alarm measures: at ``thr`` and at the false-alarm budget's threshold."""
    step = sc.steps("test") if sc.metres else None
    events = sc.events()
    al = alarm_stats(sc.labels, scores, thr, events, step_m=step)
    per = BUDGET[sc.position_unit]
    cal_steps = sc.steps("learn")[sc.calibration_start :]
    bthr = budget_threshold(calibration, cal_steps, per)
    ev = alarm_stats(sc.labels, scores, bthr, events)
    plain = float(sc.steps("test")[~sc.labels].sum())
    return {
        "auroc": _finite(auroc(sc.labels, scores)),
        "auprc": _finite(auprc(sc.labels, scores)),
        "threshold": _finite(thr),
        "detected": _finite(al.detected),
        "median_delay_scans": _finite(al.median_delay),
        "false_alarms": al.false_alarms,
        "false_alarm_rate": _finite(al.false_alarm_rate),
        "false_alarms_per_10m": None
        if al.false_alarms_per_10m is None
        else _finite(al.false_alarms_per_10m),
        "auroc_echo": None if sc.echo_labels is None else _finite(auroc(sc.echo_labels, scores)),
        "budget_threshold": _finite(bthr),
        "budget_found": sum(d is not None for d in ev.delays),
        "budget_detected": _finite(ev.detected),
        "budget_delay_scans": _finite(ev.median_delay),
        "budget_false_alarms": ev.false_alarms,
        "budget_false_alarms_per": _finite(per * ev.false_alarms / plain) if plain > 0 else None,
    }


@dataclass(frozen=True)
class TaskResult:
    """One scenario and seed: its rows, and (first seed) the scenario and the traces."""

    scenario: str
    seed: int
    rows: list[Row]
    traces: list[Trace]
    data: Scenario | None
    note: str = ""
    cpu_s: float = 0.0
    facts: dict[str, float] = field(default_factory=dict)
    borrowed: frozenset[str] = frozenset()  # detectors whose rows come from SAME_SCANS


def _borrowed(scenario: str, cfg: Config, dim: int) -> frozenset[str]:
    """The detectors not run on ``scenario``, because the scenario whose scans it shares
    (:data:`~habsom.evaluation.scenarios.SAME_SCANS`) runs too and they take no place keys:
    they would score it exactly as that one (:func:`_lend` copies their rows)."""
    base = SAME_SCANS.get(scenario)
    if base is None or base not in cfg.scenarios:
        return frozenset()
    out = set()
    for name in cfg.detectors:
        try:
            det = make_detector(name, 0, dim)
        except DetectorUnavailableError:
            continue
        if not uses_place(det):
            out.add(name)
    return frozenset(out)


def _lend(results: list[TaskResult]) -> None:
    """Each result's borrowed rows (and first-seed traces): copies of the same detector's,
    protocol's and seed's on the scenario with the same scans."""
    by = {(r.scenario, r.seed): r for r in results}
    for r in results:
        base = by.get((SAME_SCANS.get(r.scenario, ""), r.seed))
        if not r.borrowed or base is None:
            continue
        why = f"the run on {base.scenario}: the same scans, and this detector takes no places"
        for row in base.rows:
            if row.detector in r.borrowed:
                reason = why if row.status == "ok" else row.reason
                r.rows.append(msgspec.structs.replace(row, scenario=r.scenario, reason=reason))
        r.traces.extend(
            Trace(t.detector, r.scenario, t.protocol, t.scores, t.threshold)
            for t in base.traces
            if t.detector in r.borrowed
        )


def run_task(scenario: str, seed: int, cfg: Config) -> TaskResult:
    """Every detector and protocol of ``cfg`` on one scenario and seed (one process)."""
    try:
        sc = build_scenario(scenario, seed, data=cfg.data, quick=cfg.quick)
    except ScenarioUnavailableError as exc:
        rows = [
            Row(
                detector=d,
                family=DETECTORS[d].family,
                scenario=scenario,
                protocol=p,
                seed=seed,
                status="skipped",
                reason=f"scenario unavailable: {exc}",
            )
            for d in cfg.detectors
            for p in cfg.protocols
        ]
        return TaskResult(scenario, seed, rows, [], None, note=f"skipped: {exc}")
    rows, traces = [], []
    first = seed == 0
    per_scan: dict[str, float] = {}
    cpu0 = time.process_time()
    borrowed = _borrowed(scenario, cfg, sc.learn.shape[1])
    with threadpool_limits(1):  # one thread each: the workers already fill the cores
        for name in (d for d in cfg.detectors if d not in borrowed):
            for protocol in cfg.protocols:
                t0 = time.perf_counter()
                row, trace = _one(name, sc, protocol, seed, cfg, per_scan)
                row.total_s = round(time.perf_counter() - t0, 4)
                rows.append(row)
                if first and trace is not None:
                    traces.append(trace)
    note = f"{sc.description}; labels: {sc.label_source}; places: {sc.place_source}"
    facts = scenario_facts(sc.learn, sc.test, sc.labels, sc.events()) | _label_facts(sc)
    facts["place_keys"] = float(sc.places("test") is not None)
    cpu = time.process_time() - cpu0
    return TaskResult(
        scenario,
        seed,
        rows,
        traces,
        sc if first else None,
        note=note,
        cpu_s=cpu,
        facts=facts,
        borrowed=borrowed,
    )


def _label_facts(sc: Scenario) -> dict[str, float]:
    """Shares of test scans labelled novel (observable labels, and echo labels where the
    scenario has them) and the share of echo-labelled scans whose inputs the change moved."""
    out = {"novel_share": float(sc.labels.mean())}
    e = sc.echo_labels
    if e is not None:
        out["echo_share"] = float(e.mean())
        out["echo_observable"] = float(sc.labels[e].mean()) if e.any() else math.nan
    return out


@dataclass(frozen=True)
class MemoryResult:
    """The peak memory (KiB) of each detector on one scenario, seed and protocol."""

    scenario: str
    seed: int
    protocol: str
    peaks: dict[str, float]
    cpu_s: float = 0.0


def run_memory(scenario: str, seed: int, protocol: str, cfg: Config) -> MemoryResult:
    """Peak memory (KiB) of every detector of ``cfg`` on one scenario, seed and protocol.

    Untimed runs on the first :data:`MEMORY_SCANS` of each phase (``tracemalloc`` slows
    Python code several-fold); a detector that is unavailable, or whose probe predicts the
    run would take over a third of the budget, is left out.
    """
    cpu0 = time.process_time()
    try:
        sc = build_scenario(scenario, seed, data=cfg.data, quick=cfg.quick)
    except ScenarioUnavailableError:
        return MemoryResult(scenario, seed, protocol, {})
    scans = MEMORY_SCANS[cfg.quick]
    out = {}
    with threadpool_limits(1):
        for name in cfg.detectors:
            k = stride(DETECTORS[name].cap(cfg.quick), len(sc.learn) + len(sc.test))
            build = partial(_build, name, seed, sc.learn.shape[1], k)
            try:
                per_scan = _probe(build, sc)
            except DetectorUnavailableError:
                continue
            n = min(len(sc.learn), scans[0]) + min(len(sc.test), scans[1])
            if 3 * per_scan * n * (5 / 3 if protocol == "learn-then-score" else 1) < cfg.budget_s:
                out[name] = _peak_kib(build, sc, protocol, scans)
    return MemoryResult(scenario, seed, protocol, out, time.process_time() - cpu0)


# ---------------------------------------------------------------------------- all runs


def _largest(cfg: Config) -> str:
    """The scenario whose first seed carries the memory measurements (UCI, if it runs)."""
    return "uci" if "uci" in cfg.scenarios else cfg.scenarios[0]


#: A task: scenario, seed and what to run (``"scores"`` or ``"memory"``, then a protocol).
Task = tuple[str, int, str, str]


def _tasks(cfg: Config) -> list[Task]:
    """Every task, the longest first (UCI's scores, then the memory runs), so that two
    workers finish together."""
    order = sorted(cfg.scenarios, key=lambda s: not s.startswith("uci"))
    scores = [(s, seed, "scores", "") for seed in range(cfg.seeds) for s in order]
    if not cfg.memory:
        return scores
    memory = [(_largest(cfg), 0, "memory", p) for p in cfg.protocols]
    return scores[:1] + memory + scores[1:]


def run_benchmark(
    cfg: Config,
    *,
    executor: Executor | None = None,
    command: str = "habsom benchmark",
    progress: Callable[[int, int, str], None] | None = None,
) -> Result:
    """Run every scenario and seed of ``cfg`` (on ``executor`` when given) and collect rows.

    ``progress(done, total, what)`` is called as each scenario-seed task finishes. The rows
    come out in a fixed order (scenario, detector, protocol, seed) whatever the executor.
    """
    from habsom import __version__

    t0 = time.perf_counter()
    tasks = _tasks(cfg)
    job = partial(_run_task, cfg=cfg)
    results: list[TaskResult] = []
    memory: list[MemoryResult] = []
    it: Iterable[TaskResult | MemoryResult] = (
        map(job, tasks) if executor is None else executor.map(job, tasks)
    )
    for r in _announce(it, len(tasks), progress):
        (memory if isinstance(r, MemoryResult) else results).append(r)  # type: ignore[arg-type]
    for m in memory:
        for r in results:
            if r.scenario == m.scenario and r.seed == m.seed:
                for row in r.rows:
                    if row.protocol == m.protocol and row.status == "ok":
                        row.peak_memory_kib = m.peaks.get(row.detector)
    _lend(results)
    rank_s = {s: i for i, s in enumerate(cfg.scenarios)}
    rank_d = {d: i for i, d in enumerate(cfg.detectors)}
    rank_p = {p: i for i, p in enumerate(cfg.protocols)}
    rows = sorted(
        (row for r in results for row in r.rows),
        key=lambda w: (rank_s[w.scenario], rank_d[w.detector], rank_p[w.protocol], w.seed),
    )
    notes = {r.scenario: r.note for r in results if r.seed == 0}
    bench = Benchmark(
        schema_version=SCHEMA_VERSION,
        command=command,
        habsom_version=__version__,
        machine=_machine(),
        seeds=cfg.seeds,
        quick=cfg.quick,
        quantile=cfg.quantile,
        budget_s=cfg.budget_s,
        detectors=list(cfg.detectors),
        scenarios=list(cfg.scenarios),
        protocols=list(cfg.protocols),
        elapsed_s=round(time.perf_counter() - t0, 2),
        cpu_s=round(sum(r.cpu_s for r in results) + sum(m.cpu_s for m in memory), 2),
        rows=rows,
        scenario_notes={s: notes[s] for s in cfg.scenarios if s in notes},
        scenario_facts={
            s: median_facts([r.facts for r in results if r.scenario == s and r.facts])
            for s in cfg.scenarios
            if any(r.scenario == s and r.facts for r in results)
        },
    )
    return Result(
        benchmark=bench,
        traces=[t for r in results for t in r.traces],
        scenarios={r.scenario: r.data for r in results if r.data is not None},
    )


def _run_task(task: Task, cfg: Config) -> TaskResult | MemoryResult:
    scenario, seed, what, protocol = task
    if what == "memory":
        return run_memory(scenario, seed, protocol, cfg)
    return run_task(scenario, seed, cfg)


def _announce(
    it: Iterable[TaskResult | MemoryResult],
    total: int,
    progress: Callable[[int, int, str], None] | None,
) -> Iterator[TaskResult | MemoryResult]:
    for done, r in enumerate(it, 1):
        if progress is not None:
            what = f" memory, {r.protocol}" if isinstance(r, MemoryResult) else ""
            progress(done, total, f"{r.scenario} seed {r.seed}{what}")
        yield r


def _machine() -> dict[str, str]:
    import numpy

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": str(os.cpu_count() or 1),
        "numpy": numpy.__version__,
    }


def read_benchmark(text: str | bytes) -> Benchmark:
    """Parse and validate ``benchmark.json`` (``msgspec.ValidationError`` names the problem)."""
    return msgspec.json.decode(text, type=Benchmark)


def encode_benchmark(bench: Benchmark) -> bytes:
    """``benchmark.json``'s bytes (indented)."""
    return msgspec.json.format(msgspec.json.encode(bench), indent=2) + b"\n"
