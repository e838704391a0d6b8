"""Frames of a finished run for the browser view: a ``habsom score`` output (MCAP or CSV).

A log itself is viewed by replaying it as fast as possible through the live scorer
(``habsom view LOG``), which gives the map at every presentation; a score output holds the
map only as it was at the end (the MCAP's ``/habsom/efficacy``), or not at all (a CSV).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

import numpy as np

from habsom import defaults
from habsom.core.picture import GRID_VIEW
from habsom.errors import InputError

__all__ = ["is_score_output", "output_frames"]


def is_score_output(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is what ``habsom score --out`` wrote (a table with a ``novelty``
    column, or an MCAP with ``/habsom/novelty``) rather than a log."""
    p = Path(path)
    if p.suffix.lower() == ".csv":
        with p.open(newline="", encoding="utf-8", errors="replace") as fh:
            head = next(csv.reader(fh), [])
        return "novelty" in head
    if p.suffix.lower() == ".mcap":
        from mcap.reader import make_reader

        with p.open("rb") as fh:
            summary = make_reader(fh).get_summary()
        return summary is not None and any(
            c.topic == "/habsom/novelty" for c in summary.channels.values()
        )
    return False


def output_frames(
    path: str | os.PathLike[str], *, threshold: float = defaults.THRESHOLD
) -> list[dict[str, Any]]:
    """The frames of a ``habsom score`` output, one per presented scan.

    Raises
    ------
    InputError
        A file that is not a score output.
    """
    from habsom.live.view.sink import scan_frame

    p = Path(path)
    if not is_score_output(p):
        raise InputError(
            f"{p}: not a habsom score output (.csv with novelty, .mcap with /habsom/novelty)"
        )
    frames: list[dict[str, Any]] = []
    if p.suffix.lower() == ".csv":
        from habsom.io import read_csv

        t = read_csv(p)
        cols = set(t.names)
        nov = t.column("novelty")
        win = t.column("winner") if "winner" in cols else np.full(len(nov), -1)
        ts = t.column("time_s") if "time_s" in cols else np.arange(len(nov), dtype=np.float64)
        dist = t.column("distance_m") if "distance_m" in cols else None
        for k, v in enumerate(nov.tolist()):
            frames.append(
                _frame(
                    k,
                    ts[k] - ts[0],
                    None if dist is None else float(dist[k]),
                    v,
                    int(win[k]),
                    threshold,
                )
            )
        return frames

    from rosbags.highlevel import AnyReader

    by: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([p]) as r:
        for c, t_ns, raw in r.messages():
            if c.topic in (
                "/habsom/novelty",
                "/habsom/winner",
                "/habsom/novel",
                "/habsom/efficacy",
                "/scan",
            ):
                by.setdefault(c.topic, []).append((t_ns, r.deserialize(raw, c.msgtype)))
    msgs = by.get("/habsom/novelty", [])
    winners = [m.data for _, m in by.get("/habsom/winner", [])]
    novel = [m.data for _, m in by.get("/habsom/novel", [])]
    scans = by.get("/scan", [])
    eff = None
    if by.get("/habsom/efficacy"):
        img = by["/habsom/efficacy"][-1][1]
        z = np.frombuffer(img.data.tobytes(), dtype="<f4").reshape(img.height, img.width)
        if img.height > 1:  # a grid of units (a node list is a single row, not drawn)
            eff = {"kind": GRID_VIEW, "z": z.astype(float).tolist()}
    t0 = msgs[0][0] if msgs else 0
    j = 0
    for k, (t_ns, m) in enumerate(msgs):
        f = _frame(
            k,
            (t_ns - t0) / 1e9,
            None,
            float(m.data),
            int(winners[k]) if k < len(winners) else -1,
            threshold,
        )
        if k < len(novel):
            f["novel"] = bool(novel[k])
        while j + 1 < len(scans) and scans[j + 1][0] <= t_ns:
            j += 1
        if scans and scans[j][0] <= t_ns + 10**8:
            s = scans[j][1]
            a = s.angle_min + s.angle_increment * np.arange(len(s.ranges))
            f["scan"] = scan_frame(np.where(np.asarray(s.ranges) > 0, s.ranges, np.nan), a)
        if eff is not None:
            f["map"] = eff
        frames.append(f)
    return frames


def _frame(
    k: int, t: float, d: float | None, novelty: float, winner: int, threshold: float
) -> dict[str, Any]:
    return {
        "type": "frame",
        "i": k,
        "t": float(t),
        "d": d,
        "novelty": float(novelty),
        "winner": winner,
        "novel": bool(novelty >= threshold),
        "scan": None,
        "map": None,
    }
