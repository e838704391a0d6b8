"""The fleet report: the most novel segments across every log, novelty per log, and a picture.

A *segment* is a maximal run of consecutive presentations of one log whose novelty is above a
threshold. The threshold is chosen without labels, from the fleet itself: the
:data:`QUANTILE` quantile of the novelty of every presentation of every log done (so about
the top 5 % of the fleet's presentations lie above it). Segments are ranked by their novelty
above the threshold summed over the segment (a high peak and a long run both count), then by
peak. Each one names its log, its start time (seconds in the log's own clock, and UTC where
the clock is a calendar time) and its distance, so a user can open the log in Foxglove and
seek there.

A run scored against one frozen reference state (``--state ref.npz --no-learn``) ranks its
logs against that reference: the per-log table lists the logs from the most novel mean down,
with each log's mean distance to its winners beside it (a number that does not saturate as
the mismatch does). Logs whose scans mostly saw nothing within the range threshold (every
input 0) are named in one line each (:func:`out_of_range_lines`).
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from pathlib import Path

import msgspec
import numpy as np
from numpy.typing import NDArray

from habsom._atomic import atomic_path
from habsom.fleet.index import FleetIndex, LogEntry, read_index

__all__ = [
    "MAX_ROWS",
    "QUANTILE",
    "FleetReport",
    "LogNovelty",
    "Segment",
    "failure_lines",
    "find_segments",
    "out_of_range_lines",
    "write_report",
]

#: Quantile of the fleet's novelty that a segment's scans lie above.
QUANTILE = 0.95
#: Most logs ``fleet.md`` lists one by one in its per-log table, and most failed logs it
#: lists by name; beyond them it lists the most novel logs and the failures by reason (every
#: log stays in ``fleet.json`` and ``index.json``).
MAX_ROWS = 50
#: Times after this (ns since 1970) are calendar times (2001 on).
_EPOCH_NS = 10**18


class Segment(msgspec.Struct, frozen=True):
    """One run of novel presentations."""

    log: str
    result: str
    first: int
    last: int
    presentations: int
    start_s: float | None
    end_s: float | None
    duration_s: float | None
    start_utc: str | None
    distance_m: float | None
    peak_novelty: float
    mean_novelty: float
    excess: float
    foxglove: str


class LogNovelty(msgspec.Struct, frozen=True):
    """Novelty of one log."""

    log: str
    status: str
    presentations: int
    mean_novelty: float | None
    peak_novelty: float | None
    novel_fraction: float | None
    segments: int
    error: str | None = None
    mean_distance: float | None = None
    out_of_range: float | None = None


class FleetReport(msgspec.Struct, frozen=True):
    """``DIR/fleet.json``."""

    threshold: float
    quantile: float
    logs_done: int
    logs_failed: int
    presentations: int
    segments_found: int
    top: list[Segment]
    per_log: list[LogNovelty]
    mode: str = "per-log learning"
    reference: str | None = None
    max_range: float | None = None


def find_segments(novelty: NDArray[np.float64], threshold: float) -> list[tuple[int, int]]:
    """``(first, last)`` of every maximal run of ``novelty > threshold`` (inclusive).

    Examples
    --------
    >>> find_segments(np.array([0.1, 0.9, 0.8, 0.2, 0.95]), 0.5)
    [(1, 2), (4, 4)]
    """
    above = np.concatenate([[False], novelty > threshold, [False]])
    edges = np.flatnonzero(np.diff(above.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _read(path: Path) -> dict[str, NDArray[np.float64]]:
    from habsom.io.csv import read_csv

    t = read_csv(path)
    return {n: t.data[:, i] for i, n in enumerate(t.names)}


def _utc(seconds: float) -> str | None:
    if seconds * 1e9 < _EPOCH_NS:
        return None
    return dt.datetime.fromtimestamp(seconds, dt.UTC).isoformat(timespec="milliseconds")


def write_report(out_dir: str | Path, *, top: int = 10, quantile: float = QUANTILE) -> Path:
    """Write ``fleet.md``, ``fleet.json`` and ``fleet.png`` into ``out_dir`` from its index
    and results; return the path of ``fleet.md``."""
    folder = Path(out_dir)
    index: FleetIndex = read_index(folder)
    data: dict[str, dict[str, NDArray[np.float64]]] = {}
    for e in index.logs:
        if e.status == "done":
            data[e.log] = _read(folder / e.result)
    pooled = np.concatenate([d["novelty"] for d in data.values()]) if data else np.empty(0)
    threshold = float(np.quantile(pooled, quantile)) if pooled.size else 1.0
    segments: list[Segment] = []
    per_log: list[LogNovelty] = []
    for e in index.logs:
        d = data.get(e.log)
        if d is None:
            per_log.append(LogNovelty(e.log, e.status, 0, None, None, None, 0, e.error))
            continue
        nov = d["novelty"]
        runs = find_segments(nov, threshold)
        t, dist = d.get("time_s"), d.get("distance_m")
        for a, b in runs:
            seg = nov[a : b + 1]
            start = float(t[a]) if t is not None else None
            end = float(t[b]) if t is not None else None
            utc = _utc(start) if start is not None else None
            where = (
                f"{utc} UTC"
                if utc
                else (f"t = {start:.3f} s" if start is not None else f"presentation {a}")
            )
            if dist is not None:
                where += f" ({float(dist[a]):.2f} m travelled)"
            segments.append(
                Segment(
                    log=e.log,
                    result=e.result,
                    first=a,
                    last=b,
                    presentations=b - a + 1,
                    start_s=start,
                    end_s=end,
                    duration_s=end - start if start is not None and end is not None else None,
                    start_utc=utc,
                    distance_m=float(dist[a]) if dist is not None else None,
                    peak_novelty=float(seg.max()),
                    mean_novelty=float(seg.mean()),
                    excess=float((seg - threshold).sum()),
                    foxglove=f"open {e.log} in Foxglove, seek to {where}",
                )
            )
        per_log.append(
            LogNovelty(
                e.log,
                e.status,
                len(nov),
                float(nov.mean()) if len(nov) else None,
                float(nov.max()) if len(nov) else None,
                float((nov > threshold).mean()) if len(nov) else None,
                len(runs),
                mean_distance=e.mean_distance,
                out_of_range=e.out_of_range,
            )
        )
    segments.sort(key=lambda s: (-s.excess, -s.peak_novelty, s.log, s.first))
    report = FleetReport(
        threshold,
        quantile,
        index.n_done,
        index.n_failed,
        int(pooled.size),
        len(segments),
        segments[:top],
        per_log,
        index.mode,
        index.reference,
        index.max_range,
    )
    with atomic_path(folder / "fleet.json") as tmp:
        tmp.write_bytes(msgspec.json.format(msgspec.json.encode(report), indent=2))
    if data:
        _figure(folder / "fleet.png", data, threshold, report.top)
    md = folder / "fleet.md"
    with atomic_path(md) as tmp:
        tmp.write_text(_markdown(report, has_figure=bool(data)))
    return md


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def _markdown(r: FleetReport, *, has_figure: bool) -> str:
    lines = [
        "# Fleet novelty report",
        "",
        f"{r.logs_done} logs scored, {r.logs_failed} failed; {r.presentations} presentations.",
        f"A segment is a run of presentations with novelty above {r.threshold:.4g}, the "
        f"{r.quantile:g} quantile of the novelty of every presentation in the fleet "
        f"({r.segments_found} segments found). Ranked by novelty above that threshold summed "
        "over the segment.",
        "",
    ]
    if r.reference is not None:
        lines += [
            f"Every log scored against the frozen reference state `{r.reference}` (no "
            "learning), most novel first: the mean novelty ranks a log against the "
            "reference's environment (with --novelty mismatch, or a reference learned with "
            "--no-forget), the mean distance to its winners ranks it without saturating.",
            "",
        ]
    warned = out_of_range_lines(r.per_log, r.max_range)
    if warned:
        lines += [f"- {line}" for line in warned] + [""]
    if has_figure:
        lines += ["![novelty over the fleet](fleet.png)", ""]
    lines += [
        f"## The {len(r.top)} most novel segments",
        "",
        "| # | log | start (s) | start (UTC) | duration (s) | scans | distance (m) | peak | mean |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k, s in enumerate(r.top, 1):
        lines.append(
            f"| {k} | `{s.log}` | {_fmt(s.start_s, '.3f')} | {s.start_utc or '-'} | "
            f"{_fmt(s.duration_s, '.3f')} | {s.presentations} | {_fmt(s.distance_m, '.2f')} | "
            f"{s.peak_novelty:.3f} | {s.mean_novelty:.3f} |"
        )
    lines += ["", "To look at one: " + (r.top[0].foxglove if r.top else "(none)") + ".", ""]
    lines += _per_log_lines(r)
    if len(r.per_log) > MAX_ROWS and r.logs_failed:
        lines += ["", f"## Failed logs ({r.logs_failed})", ""]
        lines += [f"- {line}" for line in _failures(r.per_log, MAX_ROWS)]
    return "\n".join(lines) + "\n"


def _ranked(r: FleetReport) -> list[LogNovelty]:
    """The logs of a frozen run from the most novel mean down, the failed last; logs whose
    means agree to the three decimals shown (a saturated mismatch: 1.000) ranked by their
    mean distance. A run that learns per log keeps its order."""
    if r.mode != "frozen":
        return list(r.per_log)

    def key(p: LogNovelty) -> tuple[bool, float, float, str]:
        done = p.mean_novelty is not None
        mean = round(p.mean_novelty or 0.0, 3)
        return (not done, -mean, -(p.mean_distance or 0.0), p.log)

    return sorted(r.per_log, key=key)


def _per_log_lines(r: FleetReport) -> list[str]:
    """The per-log table of ``fleet.md`` (at most :data:`MAX_ROWS` rows)."""
    rows = _ranked(r)
    title = "## Novelty per log" + (", against the reference" if r.reference else "")
    if r.mode == "frozen":
        title += " (most novel first)"
    if len(rows) > MAX_ROWS:  # a big fleet: the most novel logs here, every one in fleet.json
        done = [p for p in rows if p.mean_novelty is not None]
        rows = sorted(done, key=lambda p: -(p.mean_novelty or 0.0))[:MAX_ROWS]
        title += f" (the {len(rows)} of highest mean novelty; all {len(r.per_log)} in fleet.json)"
    lines = [
        title,
        "",
        "| log | status | presentations | mean | peak | above threshold | segments "
        "| mean distance | every input 0 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for p in rows:
        status = p.status if p.error is None else f"failed: {p.error}"
        lines.append(
            f"| `{p.log}` | {status} | {p.presentations} | {_fmt(p.mean_novelty, '.3f')} | "
            f"{_fmt(p.peak_novelty, '.3f')} | {_fmt(p.novel_fraction, '.1%')} | {p.segments} | "
            f"{_fmt(p.mean_distance, '.3f')} | {_fmt(p.out_of_range, '.0%')} |"
        )
    return lines


def out_of_range_lines(
    per_log: Sequence[LogEntry | LogNovelty], max_range: float | None
) -> list[str]:
    """One warning line for each log whose presented scans mostly had every input 0
    (:func:`~habsom.pipeline.coverage.out_of_range_line`), in the order given."""
    from habsom.pipeline.coverage import out_of_range_line

    lines = []
    for p in per_log:
        if p.out_of_range is not None:
            line = out_of_range_line(p.log, p.out_of_range, max_range)
            if line is not None:
                lines.append(line.removeprefix("warning: "))
    return lines


def _reason(log: str, error: str) -> str:
    """A failure's reason without the log's own path (so that failures group by reason)."""
    return error.replace(f"{log}: ", "").replace(log, "LOG")


def _failures(per_log: list[LogNovelty], limit: int) -> list[str]:
    """The failed logs one a line, or, past ``limit`` of them, their reasons with a count
    and the first log of each."""
    failed = [(p.log, p.error or "failed") for p in per_log if p.status == "failed"]
    if len(failed) <= limit:
        return [f"`{log}`: {error}" for log, error in failed]
    reasons: dict[str, list[str]] = {}
    for log, error in failed:
        reasons.setdefault(_reason(log, error), []).append(log)
    ranked = sorted(reasons.items(), key=lambda kv: -len(kv[1]))
    out = [f"{len(logs)} logs: {why} (the first: `{logs[0]}`)" for why, logs in ranked[:limit]]
    if len(ranked) > limit:
        out.append(f"{len(ranked) - limit} more reasons: every failed log is in index.json")
    return out


def failure_lines(index: FleetIndex, limit: int = 10) -> list[str]:
    """What a terminal shows of a run's failed logs: one line each up to ``limit``, then one
    line saying how many more there are and where they are listed."""
    failed = [e for e in index.logs if e.status == "failed"]
    lines = [f"failed: {e.log}: {e.error}" for e in failed[:limit]]
    if len(failed) > limit:
        lines.append(
            f"... and {len(failed) - limit} more failed logs: see fleet.md (by reason) "
            "and index.json (each one)"
        )
    return lines


def _ordered(time_s: NDArray[np.float64]) -> bool:
    """Whether a log's times can be its axis: finite, never wrapping or stepping back, and
    advancing (:class:`~habsom.io.times.TimeCheck`)."""
    from habsom.io.times import TimeCheck

    if not np.isfinite(time_s).all():
        return False
    check = TimeCheck()
    check.extend(np.round(np.asarray(time_s, dtype=np.float64) * 1e9).astype(np.int64))
    return check.ordered


def _figure(
    path: Path,
    data: dict[str, dict[str, NDArray[np.float64]]],
    threshold: float,
    top: list[Segment],
) -> None:
    """Every log a row, its novelty over time since its start (or presentation), coloured;
    the top segments boxed; below, the fleet's novelty histogram and the threshold."""
    from habsom.viz.figures import pyplot, save_figure

    plt = pyplot()
    logs = list(data)
    broken = [log for log, d in data.items() if "time_s" in d and not _ordered(d["time_s"])]
    timed = not broken and all("time_s" in d for d in data.values())

    def xs(d: dict[str, NDArray[np.float64]]) -> NDArray[np.float64]:
        if timed:
            t: NDArray[np.float64] = d["time_s"] - d["time_s"][0]
            return t
        return np.arange(len(d["novelty"]), dtype=np.float64)

    span = max(float(xs(d)[-1]) if len(d["novelty"]) else 0.0 for d in data.values()) or 1.0
    bins = max(1, min(600, max(len(d["novelty"]) for d in data.values())))
    grid = np.full((len(logs), bins), np.nan)
    for i, log in enumerate(logs):
        d = data[log]
        if not len(d["novelty"]):
            continue
        col = np.minimum((xs(d) / span * bins).astype(np.int64), bins - 1)
        row = np.full(bins, -np.inf)
        np.maximum.at(row, col, d["novelty"])
        grid[i] = np.where(np.isfinite(row), row, np.nan)
    height = 2.2 + min(0.18 * len(logs), 9.0)
    fig, (ax, axh) = plt.subplots(
        2, 1, figsize=(9, height + 1.8), gridspec_kw={"height_ratios": [height, 1.8]}
    )
    im = ax.imshow(
        grid,
        aspect="auto",
        interpolation="nearest",
        cmap="magma",
        vmin=0.0,
        vmax=1.0,
        extent=(0.0, span, len(logs) - 0.5, -0.5),
    )
    fig.colorbar(im, ax=ax, label="novelty (max per bin)")
    for k, s in enumerate(top, 1):
        d = data[s.log]
        x0, x1 = float(xs(d)[s.first]), float(xs(d)[s.last])
        i = logs.index(s.log)
        ax.add_patch(
            plt.Rectangle(
                (x0, i - 0.5), max(x1 - x0, span / bins), 1.0, fill=False, ec="cyan", lw=1.0
            )
        )
        ax.annotate(
            str(k),
            (x1, i),
            color="cyan",
            fontsize=7,
            xytext=(3, 0),
            textcoords="offset points",
            va="center",
        )
    if len(logs) <= 40:
        ax.set_yticks(
            range(len(logs)), ["/".join(Path(log).parts[-2:]) for log in logs], fontsize=6
        )
    else:
        ax.set_ylabel("log")
    ax.set_xlabel(
        "time since the log's start (s)"
        if timed
        else "presentation"
        + (f" (the times of {len(broken)} logs wrap, step back or stand still)" if broken else "")
    )
    ax.set_title(
        f"novelty over the fleet ({len(logs)} logs); boxes: the most novel segments", fontsize=9
    )
    pooled = np.concatenate([d["novelty"] for d in data.values()])
    axh.hist(pooled, bins=100, range=(0.0, 1.0), color="0.4", log=True)
    axh.axvline(threshold, color="red", lw=1.0, label=f"threshold {threshold:.3g}")
    axh.set_xlabel("novelty (every presentation of the fleet)")
    axh.set_ylabel("count")
    axh.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
