"""The benchmark's report: ranked tables, computed conclusions, ROC curves and traces.

Every sentence that states a result is built from the rows (:func:`verdicts`); nothing in
the report is fixed text about the outcome.
"""

from __future__ import annotations

import math
import textwrap
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from habsom.evaluation.detectors import DEFAULT_DETECTOR
from habsom.evaluation.explain import gap_reason
from habsom.evaluation.metrics import roc_curve
from habsom.evaluation.runner import Benchmark, Result, Row

__all__ = [
    "Summary",
    "Verdict",
    "event_verdicts",
    "events_table",
    "headline_table",
    "labels_table",
    "over_budget",
    "place_table",
    "summarise",
    "verdict_summary",
    "verdict_table",
    "verdicts",
    "write_report",
]

#: AUROC gap within which habsom's best counts as level with the first.
TIE = 0.01
#: A run whose test phase raises more than this many times the false-alarm budget at the
#: budget's threshold is over budget: its events count as not found in the event ranking.
OVER = 2.0
#: Throughput ratio the target asks of habsom over the fastest peer of equal AUROC.
SPEED = 10.0
PROTOCOL_SHORT = {"learn-then-score": "LtS", "streaming": "str"}
#: The reference rows: the nearest-neighbour ceiling, and the same restricted to learning
#: scans taken near the same place (by the scans' place keys, where the scenario has them).
CEILING, PLACE_CEILING = "nearest-neighbour", "nearest-neighbour-place"


@dataclass(frozen=True)
class Summary:
    """One detector on one scenario and protocol, over seeds (medians and ranges)."""

    detector: str
    family: str
    scenario: str
    protocol: str
    seeds: int
    auroc: float
    auroc_min: float
    auroc_max: float
    auprc: float
    detected: float
    delay: float
    false_alarms_per_10m: float | None
    false_alarm_rate: float
    throughput: float
    memory_kib: float | None
    stream_mode: str
    auroc_echo: float = math.nan
    budget_detected: float = math.nan
    budget_found: float = math.nan
    budget_delay: float = math.nan
    budget_false_alarms: float = math.nan  # per 10 m (simulator) or per 100 scans
    budget_false_alarm_count: float = math.nan


def _med(values: Sequence[float | int | None]) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else math.nan


def summarise(rows: Sequence[Row]) -> tuple[list[Summary], dict[tuple[str, str, str], str]]:
    """Summaries of the ``ok`` rows, and the reason of each detector-scenario-protocol skipped."""
    groups: dict[tuple[str, str, str], list[Row]] = defaultdict(list)
    skipped: dict[tuple[str, str, str], str] = {}
    for r in rows:
        key = (r.detector, r.scenario, r.protocol)
        if r.status == "ok":
            groups[key].append(r)
        else:
            skipped.setdefault(key, r.reason)
    out = []
    for (det, sc, pr), rs in groups.items():
        skipped.pop((det, sc, pr), None)
        au = [r.auroc for r in rs if r.auroc is not None]
        per10 = [r.false_alarms_per_10m for r in rs]
        out.append(
            Summary(
                detector=det,
                family=rs[0].family,
                scenario=sc,
                protocol=pr,
                seeds=len(rs),
                auroc=_med(au),
                auroc_min=min(au) if au else math.nan,
                auroc_max=max(au) if au else math.nan,
                auprc=_med([r.auprc for r in rs]),
                detected=_med([r.detected for r in rs]),
                delay=_med([r.median_delay_scans for r in rs]),
                false_alarms_per_10m=None if all(p is None for p in per10) else _med(per10),
                false_alarm_rate=_med([r.false_alarm_rate for r in rs]),
                throughput=_med([r.throughput_scans_s for r in rs]),
                memory_kib=None
                if all(r.peak_memory_kib is None for r in rs)
                else _med([r.peak_memory_kib for r in rs]),
                stream_mode=rs[0].stream_mode,
                auroc_echo=_med([r.auroc_echo for r in rs]),
                budget_detected=_med([r.budget_detected for r in rs]),
                budget_found=_med([r.budget_found for r in rs]),
                budget_delay=_med([r.budget_delay_scans for r in rs]),
                budget_false_alarms=_med([r.budget_false_alarms_per for r in rs]),
                budget_false_alarm_count=_med([r.budget_false_alarms for r in rs]),
            )
        )
    return out, skipped


@dataclass(frozen=True)
class Verdict:
    """habsom's best detector against the best peer on one scenario and protocol."""

    scenario: str
    protocol: str
    habsom: Summary | None
    peer: Summary | None
    reference: Summary | None
    rival: Summary | None  # the fastest peer within TIE of habsom's best AUROC, if any
    reason: str = ""  # why the best peer is ahead, from measured facts (gaps over TIE)
    timed_scans: int = 0  # scans one timed call of habsom's best processed
    default: Summary | None = None  # habsom's default configuration (DEFAULT_DETECTOR)
    place_reference: Summary | None = None  # the place ceiling, where the scenario has places

    @property
    def default_gap(self) -> float:
        """habsom's default AUROC minus the best peer's (NaN where either is missing)."""
        if self.default is None or self.peer is None:
            return math.nan
        return self.default.auroc - self.peer.auroc

    @property
    def gap(self) -> float:
        """habsom's best AUROC minus the best peer's (positive: habsom ahead)."""
        if self.habsom is None or self.peer is None:
            return math.nan
        return self.habsom.auroc - self.peer.auroc

    @property
    def speedup(self) -> float:
        """habsom's best throughput over the rival's (NaN without a rival)."""
        if self.habsom is None or self.rival is None or not self.rival.throughput > 0:
            return math.nan
        return self.habsom.throughput / self.rival.throughput

    @property
    def met(self) -> bool:
        """The target: first or within TIE, and SPEED x the rival's throughput (if one)."""
        if self.habsom is None or self.peer is None:
            return False
        level = self.gap >= -TIE
        fast = self.rival is None or self.speedup >= SPEED
        return bool(level and fast)

    def sentence(self) -> str:
        """The verdict in words, from the numbers."""
        h, p = self.habsom, self.peer
        where = f"**{self.scenario}, {self.protocol}**"
        if h is None or p is None:
            return f"- {where}: not comparable (habsom or every peer was skipped)."
        if abs(self.gap) < 0.0005:
            rank = f"level with the best peer, {p.detector} ({p.auroc:.3f})"
        elif self.gap > 0:
            rank = f"first, {self.gap:.3f} AUROC above the best peer, {p.detector} ({p.auroc:.3f})"
        elif self.gap >= -TIE:
            rank = f"{-self.gap:.3f} AUROC below the best peer, {p.detector} ({p.auroc:.3f}): within {TIE}"
        else:
            rank = (
                f"{_gap(-self.gap)} AUROC below the best peer, {p.detector} ({p.auroc:.3f}): "
                f"more than {TIE} behind"
            )
        text = f"- {where}: habsom's best, {h.detector} (AUROC {h.auroc:.3f}), is {rank}."
        d = self.default
        if d is not None and d.detector != h.detector:
            text += (
                f" habsom's default, {d.detector}, reaches {d.auroc:.3f} "
                f"({'+' if self.default_gap >= 0 else ''}{_gap(self.default_gap)} on the best peer)."
            )
        if self.reason:
            text += f" Why: {self.reason}."
        if self.rival is not None:
            text += (
                f" The fastest peer of equal AUROC (within {TIE}), {self.rival.detector}, "
                f"runs at {self.rival.throughput:,.0f} scans/s; habsom's best at "
                f"{h.throughput:,.0f} scans/s, {_ratio(self.speedup)}x."
            )
            if self.speedup < SPEED and self.timed_scans and h.throughput > 0:
                ms = 1e3 * self.timed_scans / h.throughput
                text += (
                    f" habsom's best took {ms:.2f} ms of CPU for the {self.timed_scans:,} "
                    "scans of its one timed call."
                )
        else:
            text += " No peer comes within 0.01 of it."
        ref = self.reference
        if ref is not None:
            text += f" The nearest-neighbour ceiling reaches {ref.auroc:.3f}"
            pref = self.place_reference
            text += "." if pref is None else f"; restricted to the same place, {pref.auroc:.3f}."
        text += " Target met." if self.met else " Target not met."
        return text


def _refit_block(detector: str, facts: dict[str, float]) -> int | None:
    """Scans a batch detector scores between refits when streaming (None: it learns online)."""
    from habsom.evaluation.detectors import DETECTORS, BatchDetector

    spec = DETECTORS.get(detector)
    cls = getattr(spec, "build", None)
    if (
        spec is None
        or spec.online
        or not (isinstance(cls, type) and issubclass(cls, BatchDetector))
    ):
        return None
    if cls.stream is not BatchDetector.stream:  # its own exact stream (the ceiling)
        return None
    n = int(facts.get("n_learn", 0) + facts.get("n_test", 0))
    return max(cls.refit.block, n // 10)


def _habsom_best(summaries: Sequence[Summary], sc: str, pr: str) -> Summary | None:
    mine = [
        s
        for s in summaries
        if s.scenario == sc and s.protocol == pr and s.family == "habsom" and math.isfinite(s.auroc)
    ]
    return max(mine, key=lambda s: s.auroc, default=None)


def verdicts(summaries: Sequence[Summary], bench: Benchmark) -> list[Verdict]:
    """One :class:`Verdict` per scenario and protocol, in the benchmark's order.

    Where the best peer is more than :data:`TIE` ahead, the verdict carries the reason,
    built from the scenario's measured facts (:func:`~habsom.evaluation.explain.gap_reason`).
    """
    out = []
    for sc in bench.scenarios:
        for pr in bench.protocols:
            here = [
                s
                for s in summaries
                if s.scenario == sc and s.protocol == pr and math.isfinite(s.auroc)
            ]
            peers = [s for s in here if s.family not in ("habsom", "reference")]
            refs = [s for s in here if s.family == "reference"]
            best = _habsom_best(summaries, sc, pr)
            peer = max(peers, key=lambda s: s.auroc, default=None)
            rival = None
            if best is not None:
                equal = [s for s in peers if s.auroc >= best.auroc - TIE]
                rival = max(equal, key=lambda s: s.throughput, default=None)
            ref = next((s for s in refs if s.detector == CEILING), None)
            pref = next((s for s in refs if s.detector == PLACE_CEILING), None)
            if not bench.scenario_facts.get(sc, {}).get("place_keys"):
                pref = None  # no place keys: it is the plain ceiling
            reason = ""
            if best is not None and peer is not None and best.auroc < peer.auroc - TIE:
                other = [p for p in bench.protocols if p != pr]
                mate = _habsom_best(summaries, sc, other[0]) if other else None
                reason = gap_reason(
                    peer=peer.detector,
                    peer_auroc=peer.auroc,
                    habsom=best.detector,
                    habsom_auroc=best.auroc,
                    protocol=pr,
                    facts=bench.scenario_facts.get(sc, {}),
                    ceiling=None if ref is None else ref.auroc,
                    habsom_other_protocol=None if mate is None else mate.auroc,
                    refit_block=_refit_block(peer.detector, bench.scenario_facts.get(sc, {})),
                )
            facts = bench.scenario_facts.get(sc, {})
            timed = int(
                facts.get("n_test", 0)
                if pr == "learn-then-score"
                else facts.get("n_learn", 0) + facts.get("n_test", 0)
            )
            default = next(
                (s for s in here if s.detector == DEFAULT_DETECTOR and s.family == "habsom"), None
            )
            out.append(Verdict(sc, pr, best, peer, ref, rival, reason, timed, default, pref))
    return out


def _gap(x: float) -> str:
    """An AUROC gap to 3 decimals, or 4 where 3 would round it onto the tie margin.

    >>> _gap(0.0183), _gap(0.0104), _gap(-0.0104)
    ('0.018', '0.0104', '-0.0104')
    """
    return f"{x:.4f}" if round(abs(x), 3) == TIE else f"{x:.3f}"


def _ratio(x: float) -> str:
    """A throughput ratio to 1 decimal, or 2 where 1 would round it onto the target.

    >>> _ratio(7.26), _ratio(9.98), _ratio(10.04)
    ('7.3', '9.98', '10.04')
    """
    return f"{x:.2f}" if round(x, 1) == SPEED else f"{x:.1f}"


def verdict_summary(vs: Sequence[Verdict]) -> str:
    """One paragraph, computed from the verdicts: where habsom's best is level, where behind.

    >>> verdict_summary([])
    'No scenario and protocol has both habsom and a peer to compare.'
    """
    ok = [v for v in vs if v.habsom is not None and v.peer is not None]
    if not ok:
        return "No scenario and protocol has both habsom and a peer to compare."
    level = [v for v in ok if v.gap >= -TIE]
    behind = [v for v in ok if v.gap < -TIE]

    def name(v: Verdict) -> str:
        return f"{v.scenario} {PROTOCOL_SHORT[v.protocol]}"

    parts = [
        f"habsom's best is first or within {TIE} AUROC of the best peer on {len(level)} of "
        f"{len(ok)} scenario-protocol pairs"
        + (f" ({', '.join(name(v) for v in level)})" if level else "")
    ]
    if behind:
        parts.append(
            f"more than {TIE} behind on {len(behind)} ("
            + ", ".join(f"{name(v)} by {_gap(-v.gap)}" for v in behind)
            + ")"
        )
    text = "; ".join(parts) + "."
    ratios = [v.speedup for v in level if v.rival is not None and math.isfinite(v.speedup)]
    if ratios:
        fast = sum(r >= SPEED for r in ratios)
        text += (
            f" Where it is level, its throughput is {_ratio(min(ratios))}x to "
            f"{_ratio(max(ratios))}x "
            f"that of the fastest peer within {TIE} ({fast} of {len(ratios)} at the "
            f"{SPEED:g}x the target asks)."
        )
    met = sum(v.met for v in vs)
    text += f" The target is met on {met} of {len(vs)}."
    return text


def verdict_table(vs: Sequence[Verdict]) -> str:
    """habsom's best against the best peer, one row per scenario and protocol (Markdown)."""
    lines = [
        f"| scenario | protocol | habsom default ({DEFAULT_DETECTOR}) | its gap | habsom's best "
        "| best peer | AUROC gap | throughput vs fastest equal peer | target |",
        "|---|---|---:|---:|---|---|---:|---|---|",
    ]
    for v in vs:
        h, p = v.habsom, v.peer
        if h is None or p is None:
            lines.append(
                f"| {v.scenario} | {v.protocol} | - | - | - | - | - | - | not comparable |"
            )
            continue
        speed = (
            "no peer within 0.01" if v.rival is None else f"{_ratio(v.speedup)}x {v.rival.detector}"
        )
        d, dg = v.default, v.default_gap
        default = "-" if d is None else f"{d.auroc:.3f}"
        dgap = "-" if not math.isfinite(dg) else f"{'+' if dg >= 0 else ''}{_gap(dg)}"
        lines.append(
            f"| {v.scenario} | {v.protocol} | {default} | {dgap} | {h.detector} {h.auroc:.3f} "
            f"| {p.detector} {p.auroc:.3f} | {'+' if v.gap >= 0 else ''}{_gap(v.gap)} | {speed} "
            f"| {'met' if v.met else 'not met'} |"
        )
    return "\n".join(lines)


def _fmt(x: float | None, spec: str = ".3f") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, spec)


def headline_table(summaries: Sequence[Summary], bench: Benchmark) -> str:
    """Median AUROC of every detector (rows, ranked) on every scenario and protocol."""
    cols = [(sc, pr) for sc in bench.scenarios for pr in bench.protocols]
    cell = {(s.detector, s.scenario, s.protocol): s for s in summaries}
    ranked = sorted(
        bench.detectors,
        key=lambda d: (
            -_med([cell[d, sc, pr].auroc for sc, pr in cols if (d, sc, pr) in cell] or [math.nan])
            if any((d, sc, pr) in cell for sc, pr in cols)
            else math.inf
        ),
    )
    head = "| detector | " + " | ".join(f"{sc} {PROTOCOL_SHORT[pr]}" for sc, pr in cols)
    lines = [head + " | median (the rank) |", "|---|" + "---:|" * (len(cols) + 1)]
    best = {
        c: max(
            (s.auroc for s in summaries if (s.scenario, s.protocol) == c),
            default=math.nan,
        )
        for c in cols
    }
    for d in ranked:
        cells = []
        for c in cols:
            s = cell.get((d, *c))
            if s is None:
                cells.append("skip")
            elif math.isfinite(s.auroc) and s.auroc == best[c]:
                cells.append(f"**{s.auroc:.3f}**")
            else:
                cells.append(_fmt(s.auroc))
        rank = _med([cell[d, sc, pr].auroc for sc, pr in cols if (d, sc, pr) in cell] or [math.nan])
        lines.append(f"| {d} | " + " | ".join(cells) + f" | {_fmt(rank)} |")
    return "\n".join(lines)


def over_budget(s: Summary) -> bool:
    """Whether the test phase's plain scans raised more than one false alarm, and more than
    :data:`OVER` times the budget, at the budget's threshold (the scores drifted above the
    learning phase's; one alarm on a short plain route is not taken for a drift)."""
    rate, count = s.budget_false_alarms, s.budget_false_alarm_count
    return math.isfinite(rate) and rate > OVER and math.isfinite(count) and count > 1


def _found(s: Summary) -> float:
    """Share of events found at the budget; 0 where the test phase went over budget."""
    if over_budget(s) or not math.isfinite(s.budget_detected):
        return 0.0
    return s.budget_detected


def _events_rank(s: Summary) -> tuple[float, float]:
    """Sort key: most events found at the budget first, then the shortest median delay."""
    found = _found(s)
    delay = s.budget_delay if found > 0 and math.isfinite(s.budget_delay) else math.inf
    return -found, delay


def _events_cell(s: Summary | None, best: float) -> str:
    if s is None:
        return "skip"
    if not math.isfinite(s.budget_detected):
        return "-"
    text = f"{s.budget_detected:.0%} ({_fmt(s.budget_delay, '.0f')})"
    if over_budget(s):
        return f"{text} over: {s.budget_false_alarms:.1f}"
    return f"**{text}**" if best > 0 and s.budget_detected == best else text


def events_table(summaries: Sequence[Summary], bench: Benchmark) -> str:
    """Events found at the false-alarm budget and median delay: detectors ranked (Markdown).

    Rows are ranked by the mean, over the scenario-protocol pairs, of the share of events
    found, then by the mean median delay; bold: the most found on the column.
    """
    cols = [(sc, pr) for sc in bench.scenarios for pr in bench.protocols]
    cell = {(s.detector, s.scenario, s.protocol): s for s in summaries}

    def key(d: str) -> tuple[float, float]:
        mine = [cell[d, sc, pr] for sc, pr in cols if (d, sc, pr) in cell]
        if not mine:
            return math.inf, math.inf
        ranks = [_events_rank(s) for s in mine]
        return float(np.mean([r[0] for r in ranks])), float(
            np.mean([min(r[1], 1e9) for r in ranks])
        )

    best = {
        c: max((_found(s) for s in summaries if (s.scenario, s.protocol) == c), default=math.nan)
        for c in cols
    }
    head = "| detector | " + " | ".join(f"{sc} {PROTOCOL_SHORT[pr]}" for sc, pr in cols) + " |"
    lines = [head, "|---|" + "---:|" * len(cols)]
    for d in sorted(bench.detectors, key=key):
        name = f"**{d}** (habsom default)" if d == DEFAULT_DETECTOR else d
        cells = [_events_cell(cell.get((d, *c)), best[c]) for c in cols]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def event_verdicts(summaries: Sequence[Summary], bench: Benchmark) -> tuple[str, str]:
    """habsom's default against the best peer by events found at the budget: a sentence and
    a table, one row per scenario and protocol (the best peer: most found, then soonest)."""
    lines = [
        f"| scenario | protocol | habsom default ({DEFAULT_DETECTOR}): found (delay) | best peer "
        "| found (delay) | default finds as many |",
        "|---|---|---:|---|---:|---|",
    ]
    met, total = 0, 0
    for sc in bench.scenarios:
        for pr in bench.protocols:
            here = [s for s in summaries if s.scenario == sc and s.protocol == pr]
            peers = [s for s in here if s.family not in ("habsom", "reference")]
            peer = min(peers, key=lambda s: (*_events_rank(s), s.detector), default=None)
            d = next((s for s in here if s.detector == DEFAULT_DETECTOR), None)
            if d is None or peer is None:
                lines.append(f"| {sc} | {pr} | - | - | - | not comparable |")
                continue
            total += 1
            ok = _found(d) >= _found(peer)
            met += ok
            lines.append(
                f"| {sc} | {pr} | {_events_cell(d, math.nan)} | {peer.detector} "
                f"| {_events_cell(peer, math.nan)} | {'yes' if ok else 'no'} |"
            )
    text = (
        f"habsom's default ({DEFAULT_DETECTOR}) finds at least as many events as the best peer "
        f"at the same budget on {met} of {total} scenario-protocol pairs."
        if total
        else f"No scenario and protocol has both habsom's default ({DEFAULT_DETECTOR}) and a peer."
    )
    return text, "\n".join(lines)


def labels_table(summaries: Sequence[Summary], bench: Benchmark) -> str:
    """Observable against echo labels on the simulator's scenarios, and the ceiling's AUROC
    under each (Markdown; empty where no scenario has echo labels)."""
    rows = []
    for sc in bench.scenarios:
        f = bench.scenario_facts.get(sc, {})
        if "echo_share" not in f:
            continue
        cells = []
        for pr in bench.protocols:
            ref = next(
                (
                    s
                    for s in summaries
                    if s.scenario == sc and s.protocol == pr and s.detector == CEILING
                ),
                None,
            )
            cells.append("-" if ref is None else f"{_fmt(ref.auroc_echo)} -> {_fmt(ref.auroc)}")
        rows.append(
            f"| {sc} | {_fmt(f.get('novel_share'), '.0%')} | {_fmt(f.get('echo_share'), '.0%')} "
            f"| {_fmt(f.get('echo_observable'), '.0%')} | " + " | ".join(cells) + " |"
        )
    if not rows:
        return ""
    head = (
        "| scenario | novel (observable) | novel (echo) | echo-labelled scans the change is "
        "visible in | "
        + " | ".join(
            f"ceiling AUROC {PROTOCOL_SHORT[pr]}: echo -> observable" for pr in bench.protocols
        )
        + " |"
    )
    return "\n".join([head, "|---|---:|---:|---:|" + "---|" * len(bench.protocols), *rows])


def place_table(summaries: Sequence[Summary], bench: Benchmark) -> str:
    """The plain and the place-restricted ceiling side by side on every scenario with place
    keys (Markdown; empty where none has them or either row is missing)."""
    cell = {(s.detector, s.scenario, s.protocol): s for s in summaries}
    rows = []
    for sc in bench.scenarios:
        if not bench.scenario_facts.get(sc, {}).get("place_keys"):
            continue
        for pr in bench.protocols:
            plain, here = cell.get((CEILING, sc, pr)), cell.get((PLACE_CEILING, sc, pr))
            if plain is None or here is None:
                continue
            gap = here.auroc - plain.auroc
            rows.append(
                f"| {sc} | {pr} | {_fmt(plain.auroc)} [{_fmt(plain.auroc_min)}, "
                f"{_fmt(plain.auroc_max)}] | {_fmt(here.auroc)} [{_fmt(here.auroc_min)}, "
                f"{_fmt(here.auroc_max)}] | {'+' if gap >= 0 else ''}{_fmt(gap)} |"
            )
    if not rows:
        return ""
    head = (
        f"| scenario | protocol | ceiling ({CEILING}) AUROC [min, max] | at the same place "
        f"({PLACE_CEILING}) | place minus plain |"
    )
    return "\n".join([head, "|---|---|---:|---:|---:|", *rows])


def _place_parts(summaries: Sequence[Summary], bench: Benchmark) -> list[str]:
    from habsom.evaluation.detectors import PLACE_TOLERANCE_M
    from habsom.evaluation.scenarios import DRIFT_SCALE

    table = place_table(summaries, bench)
    if not table:
        return []
    return [
        "",
        "## The ceiling at the same place",
        "",
        f"{PLACE_CEILING}: each test scan's distance to the nearest learning scan taken within "
        f"{PLACE_TOLERANCE_M:g} m of the same place by the odometry (the metres it measured "
        "since the start of the pass; in streaming, the earlier scans within it), where the "
        f'plain ceiling, {CEILING}, takes the nearest learning scan anywhere. It asks "is '
        'this what I saw here?" where the plain one asks "have I seen this anywhere?": a '
        "door closed where it stood open looks like the closed doors elsewhere. Without place "
        "keys (the real logs) it is the plain ceiling. The `-drift` scenarios are the same "
        "scans with the test passes' odometry "
        f"{DRIFT_SCALE:.0%} long.",
        "",
        table,
    ]


def _detail(summaries: Sequence[Summary], sc: str, pr: str, metres: bool) -> str:
    here = sorted(
        (s for s in summaries if s.scenario == sc and s.protocol == pr),
        key=lambda s: -s.auroc if math.isfinite(s.auroc) else math.inf,
    )
    fa = "false alarms / 10 m" if metres else "false-alarm rate"
    budget = "false alarms / 10 m" if metres else "false alarms / 100 scans"
    lines = [
        f"| detector | AUROC [min, max] | AUROC, echo labels | AUPRC | events found | delay "
        f"(scans) | {fa} | at the budget: events found (delay) | {budget} | scans/s | peak KiB |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in here:
        fav = _fmt(s.false_alarms_per_10m, ".2f") if metres else _fmt(s.false_alarm_rate, ".3f")
        lines.append(
            f"| {s.detector} | {_fmt(s.auroc)} [{_fmt(s.auroc_min)}, {_fmt(s.auroc_max)}] "
            f"| {_fmt(s.auroc_echo)} | {_fmt(s.auprc)} | {_fmt(s.detected, '.0%')} "
            f"| {_fmt(s.delay, '.0f')} | {fav} | {_events_cell(s, math.nan)} "
            f"| {_fmt(s.budget_false_alarms, '.2f')} "
            f"| {_fmt(s.throughput, ',.0f')} | {_fmt(s.memory_kib, ',.0f')} |"
        )
    return "\n".join(lines)


def _events_parts(summaries: Sequence[Summary], bench: Benchmark) -> list[str]:
    text, table = event_verdicts(summaries, bench)
    return [
        "",
        "## Events found at one false alarm per 10 m (simulator) or per 100 scans (real data)",
        "",
        "Each cell: the share of events (runs of novel scans) with an alarm, and in brackets "
        "the median delay to the first alarm (scans). The threshold is set without labels, "
        "from the learning phase: the lowest at which the scores of its last pass or lap "
        "(its last third where it is one run; in learn-then-score, scored by a copy fitted "
        "on the runs before) raise at most one alarm per 10 m of route or per 100 scans. "
        "The budget holds on the learning phase; where the test phase's plain scans raise "
        f"more than one false alarm and more than {OVER:g} times the budget (the scores "
        "drifted above the learning phase's), the "
        "cell says `over:` and the false alarms per 10 m or per 100 scans, and its events "
        "count as not found. Ranked by the mean share found, then the mean delay; bold: the "
        "most found on the column.",
        "",
        events_table(summaries, bench),
        "",
        text,
        "",
        table,
    ]


def _verdict_parts(vs: Sequence[Verdict]) -> list[str]:
    n_met = sum(v.met for v in vs)
    return [
        "",
        f"## habsom against the best peer ({n_met} of {len(vs)} scenario-protocol pairs meet "
        f"the target: first or within {TIE} AUROC, at {SPEED:g}x the throughput of the "
        f"fastest peer of equal AUROC); habsom's default is {DEFAULT_DETECTOR}",
        "",
        verdict_summary(vs),
        "",
        verdict_table(vs),
        "",
        *[v.sentence() for v in vs],
    ]


def _labels_parts(summaries: Sequence[Summary], bench: Benchmark) -> list[str]:
    table = labels_table(summaries, bench)
    if not table:
        return []
    return [
        "",
        "## Labels: observable against echo (simulator)",
        "",
        "Observable: some sonar reads more than 5 cm from the same pass driven without the "
        "change (same path, same noise). Echo: a sonar echoed from a new feature, or would "
        "have from one that is gone, whatever it read. The ceiling is the nearest-neighbour "
        "reference.",
        "",
        table,
    ]


def write_report(result: Result, out: Path) -> list[Path]:
    """Write ``BENCHMARK.md`` and the figures into ``out``; return the files written."""
    from habsom._atomic import atomic_path

    bench = result.benchmark
    summaries, skipped = summarise(bench.rows)
    vs = verdicts(summaries, bench)
    figures = _figures(result, summaries, out)
    metres = {sc: result.scenarios[sc].metres for sc in bench.scenarios if sc in result.scenarios}
    parts = [
        "# Novelty detectors side by side on labelled robot data",
        "",
        f"Command: `{bench.command}` ({bench.seeds} seed{'s' * (bench.seeds != 1)}"
        f"{', quick' if bench.quick else ''}; {bench.elapsed_s:.0f} s on "
        f"{bench.machine.get('cpus', '?')} CPUs, Python {bench.machine.get('python', '?')}, "
        f"habsom {bench.habsom_version}). Every number below is a median over seeds. "
        "Labels are the observable ones: a scan is novel where the change moved one of its "
        "inputs (see Labels).",
        *_events_parts(summaries, bench),
        "",
        "## Median AUROC (bold: the best on the column; LtS: learn-then-score, str: streaming)",
        "",
        headline_table(summaries, bench),
        *_verdict_parts(vs),
        *_labels_parts(summaries, bench),
        *_place_parts(summaries, bench),
        "",
        "## Per scenario",
        "",
        f"Alarm threshold: the {bench.quantile:g} quantile of learning-phase scores (no "
        "labels); at the budget: the threshold of the first table. Delay: scans from an "
        "event's first labelled scan to the first alarm, over the events found. Throughput: "
        "scans/s of scoring (learn-then-score) or of score-then-learn (streaming), measured "
        "in the same run for every detector.",
    ]
    for sc in bench.scenarios:
        parts += ["", f"### {sc}", "", bench.scenario_notes.get(sc, "")]
        for pr in bench.protocols:
            parts += ["", f"{pr}:", "", _detail(summaries, sc, pr, metres.get(sc, False))]
    modes = sorted({(s.detector, s.stream_mode) for s in summaries if s.protocol == "streaming"})
    if modes:
        parts += ["", "## How each detector streams", ""]
        parts += [f"- {d}: {m}" for d, m in modes]
    if skipped:
        parts += [
            "",
            "## Skipped",
            "",
            "| detector | scenario | protocol | reason |",
            "|---|---|---|---|",
        ]
        parts += [f"| {d} | {s} | {p} | {why} |" for (d, s, p), why in sorted(skipped.items())]
    if figures:
        parts += ["", "## Figures", ""]
        parts += [f"![{f.stem}]({f.name})" for f in figures]
    md = out / "BENCHMARK.md"
    with atomic_path(md) as tmp:
        tmp.write_text("\n".join(parts) + "\n", encoding="utf-8")
    return [md, *figures]


# ---------------------------------------------------------------------------- figures


def _best(
    summaries: Sequence[Summary], sc: str, pr: str, fams: set[str], exclude: bool
) -> str | None:
    here = [
        s
        for s in summaries
        if s.scenario == sc
        and s.protocol == pr
        and math.isfinite(s.auroc)
        and ((s.family not in fams) if exclude else (s.family in fams))
    ]
    return max(here, key=lambda s: s.auroc).detector if here else None


def _figures(result: Result, summaries: Sequence[Summary], out: Path) -> list[Path]:
    try:
        from habsom.viz.figures import pyplot, save_figure
    except ImportError:  # matplotlib missing: the tables are still written
        return []
    plt = pyplot()
    bench = result.benchmark
    traces = {(t.detector, t.scenario, t.protocol): t for t in result.traces}
    scen = [s for s in bench.scenarios if s in result.scenarios]
    if not scen:
        return []
    files = []
    # up to three scenarios a row, each with its protocols side by side
    n_pr, per_row = len(bench.protocols), min(3, len(scen))
    n_rows = math.ceil(len(scen) / per_row)
    fig, axes = plt.subplots(
        n_rows,
        per_row * n_pr,
        figsize=(3.0 * per_row * n_pr, 3.0 * n_rows),
        squeeze=False,
        sharex=True,
        sharey=True,
    )
    for ax in axes.flat[len(scen) * n_pr :]:
        ax.set_visible(False)
    for j, sc in enumerate(scen):
        for i, pr in enumerate(bench.protocols):
            row, col = j // per_row, (j % per_row) * n_pr + i
            ax = axes[row][col]
            labels = result.scenarios[sc].labels
            hab = _best(summaries, sc, pr, {"habsom"}, exclude=False)
            peer = _best(summaries, sc, pr, {"habsom", "reference"}, exclude=True)
            for d in bench.detectors:
                t = traces.get((d, sc, pr))
                if t is None or not np.isfinite(t.scores).all():
                    continue
                fpr, tpr = roc_curve(labels, t.scores)
                fam = next((s.family for s in summaries if s.detector == d), "")
                if d == hab:
                    ax.plot(fpr, tpr, color="C3", lw=1.8, label=f"{d} (habsom best)")
                elif d == peer:
                    ax.plot(fpr, tpr, color="C0", lw=1.8, label=f"{d} (best peer)")
                elif fam == "reference":
                    ls = "--" if d == CEILING else ":"
                    ax.plot(fpr, tpr, color="k", lw=1.0, ls=ls, label=d)
                elif fam == "habsom":
                    ax.plot(fpr, tpr, color="C3", lw=0.6, alpha=0.5)
                else:
                    ax.plot(fpr, tpr, color="0.6", lw=0.5, alpha=0.7)
            ax.plot([0, 1], [0, 1], color="0.85", lw=0.6)
            ax.set_title(f"{sc}, {pr}", fontsize=8)
            ax.legend(fontsize=5.5, loc="lower right")
            if row == n_rows - 1 or (row + 1) * per_row * n_pr + col >= len(scen) * n_pr:
                ax.set_xlabel("false positive rate", fontsize=7)
                ax.xaxis.set_tick_params(labelbottom=True)
            if col == 0:
                ax.set_ylabel("true positive rate", fontsize=7)
            ax.tick_params(labelsize=6)
    fig.suptitle(
        "ROC curves, first seed (red: habsom, thick = its best; blue: best peer; grey: other "
        "peers; dashed: nearest-neighbour ceiling; dotted: the same at the same place)",
        fontsize=8,
    )
    fig.tight_layout()
    path = out / "roc.png"
    save_figure(fig, path, dpi=130)
    files.append(path)
    for sc in scen:
        path = out / f"trace-{sc}.png"
        _trace_figure(plt, result, summaries, sc, traces, path, save_figure)
        files.append(path)
    return files


def _trace_figure(plt, result, summaries, sc, traces, path, save_figure) -> None:  # type: ignore[no-untyped-def]
    bench = result.benchmark
    data = result.scenarios[sc]
    pr = "learn-then-score" if "learn-then-score" in bench.protocols else bench.protocols[0]
    picks = [
        (_best(summaries, sc, pr, {"habsom"}, exclude=False), "C3", "habsom's best"),
        (_best(summaries, sc, pr, {"habsom", "reference"}, exclude=True), "C0", "best peer"),
        ("nearest-neighbour", "k", "ceiling"),
    ]
    picks = [(d, c, w) for d, c, w in picks if d is not None and (d, sc, pr) in traces]
    if not picks:
        return
    fig, axes = plt.subplots(
        len(picks), 1, figsize=(9, 1.9 * len(picks) + 0.4), sharex=True, squeeze=False
    )
    x = data.position
    for ax, (d, colour, what) in zip(axes[:, 0], picks, strict=True):
        t = traces[(d, sc, pr)]
        lo, hi = float(np.min(t.scores)), float(np.max(t.scores))
        span = hi - lo if hi > lo else 1.0
        band = lo - 0.18 * span
        ax.plot(x, t.scores, color=colour, lw=0.8)
        ax.axhline(t.threshold, color="0.4", lw=0.7, ls=":", label="alarm threshold")
        ax.fill_between(
            x,
            band,
            lo - 0.05 * span,
            where=data.labels,
            color="C1",
            step="mid",
            lw=0,
            label="labelled novel",
        )
        if data.echo_labels is not None:  # the echo labels, in a band of their own below
            ax.fill_between(
                x,
                band - 0.15 * span,
                band - 0.02 * span,
                where=data.echo_labels,
                color="C4",
                alpha=0.5,
                step="mid",
                lw=0,
                label="echo label",
            )
            band -= 0.15 * span
        for s in data.segments[1:]:
            ax.axvline(x[s], color="0.7", lw=0.6, ls="--")
        ax.set_ylim(band - 0.02 * span, hi + 0.05 * span)
        ax.set_ylabel("score", fontsize=7)
        ax.set_title(f"{d} ({what})", fontsize=8, loc="left")
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=6, loc="upper right")
    unit = "distance along the test route (m)" if data.metres else "test scan"
    axes[-1, 0].set_xlabel(unit, fontsize=7)
    title = f"{sc}: {data.description} ({pr}, seed {data.seed}); orange: labelled novel"
    title += "; purple: echo labels" if data.echo_labels is not None else ""
    fig.suptitle(textwrap.fill(title, 130), fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
